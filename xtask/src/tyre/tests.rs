//! Tests of `cargo xtask tyre`: the output files, their columns and the bad-input paths.

use std::path::PathBuf;

use super::{TyreArgs, field_line, run};
use crate::output::is_input_error;

fn scratch_dir(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("monorail-xtask-tyre-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn writes_curves_with_unit_named_columns() {
    let out = scratch_dir("curves");
    run(TyreArgs { fz: vec![5000.0, 20000.0], law: None, params: None, out: out.clone() })
        .expect("default run succeeds");
    let text = std::fs::read_to_string(out.join("tyre_curves.csv")).expect("csv written");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    assert_eq!(
        header,
        [
            "sx",
            "fx_n@fz=5000N",
            "fx_n@fz=20000N",
            "slip_angle_rad",
            "fy_n@fz=5000N",
            "fy_n@fz=20000N",
            "deflection_m",
            "fz_n"
        ]
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|line| line.split(',').map(|v| v.parse().expect("numeric cell")).collect())
        .collect();
    assert_eq!(rows.len(), super::N_POINTS);
    for row in &rows {
        // Fx has the sign of sx, Fy the opposite sign of the slip angle; |F| ≤ μ0·Fz with
        // μ0 = 0.7 for the default tyre; Fz = k_z·max(δ, 0) with k_z = 1.2e6 N/m (δ̇ = 0),
        // to rounding (1e-9 N).
        assert!(row[1] * row[0] >= 0.0 && row[2] * row[0] >= 0.0);
        assert!(row[4] * row[3] <= 0.0 && row[5] * row[3] <= 0.0);
        assert!(row[1].abs() <= 0.7 * 5000.0 && row[2].abs() <= 0.7 * 20000.0);
        assert!(row[4].abs() <= 0.7 * 5000.0 && row[5].abs() <= 0.7 * 20000.0);
        assert!((row[7] - 1.2e6 * row[6].max(0.0)).abs() <= 1e-9);
    }
    for svg in ["tyre_fx.svg", "tyre_fy.svg", "tyre_fz.svg"] {
        let text = std::fs::read_to_string(out.join(svg)).expect("svg written");
        assert!(text.starts_with("<svg"), "{svg}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_parameter_file_is_input_error_naming_file_line_and_field() {
    let dir = scratch_dir("bad");
    std::fs::create_dir_all(&dir).expect("scratch dir");
    let path = dir.join("tyre.toml");
    let text = "radial_stiffness_n_per_m = 1.2e6\nradial_damping_n_s_per_m = 2.0e3\n\
        longitudinal_slip_stiffness_n = 4.0e5\ncornering_stiffness_n_per_rad = 2.0e5\n\
        static_friction = 0.6\ndynamic_friction = 0.7\nradius_m = 0.43\nwidth_m = 0.25\n";
    std::fs::write(&path, text).expect("write toml");
    let err =
        run(TyreArgs { fz: vec![], law: None, params: Some(path.clone()), out: dir.join("out") })
            .expect_err("μ1 > μ0 is rejected");
    assert!(is_input_error(&err));
    let message = format!("{err:#}");
    assert!(message.contains("tyre.toml") && message.contains("line 6"), "{message}");
    assert!(message.contains("dynamic_friction"), "{message}");
    // A load that is not positive is bad input too.
    let err = run(TyreArgs { fz: vec![-1.0], law: None, params: None, out: dir.join("out") })
        .expect_err("negative load");
    assert!(is_input_error(&err));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn field_line_finds_plain_and_inline_keys() {
    let text = "a = 1\n radius_m = 2\nlaw = { load_proportional = { nominal_load_n = 0.0 } }\n";
    assert_eq!(field_line(text, "radius_m"), Some(2));
    assert_eq!(field_line(text, "cornering_stiffness_law.nominal_load_n"), Some(3));
    assert_eq!(field_line(text, "width_m"), None);
    // A key that is only a suffix of another is not matched.
    assert_eq!(field_line("xradius_m = 1\n", "radius_m"), None);
}
