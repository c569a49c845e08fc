//! Track irregularity spectra (PSD) and seeded profile synthesis for four-rail guideways.
//!
//! Work in progress: see the issue tracker and `docs/ARCHITECTURE.md`.
