//! Unit tests of monorail-track: spectra, synthesis statistics, guideway sampling, errors.
