use super::*;
use crate::ned::{AccelNed, Euler321, PositionNed, VelocityNed};

fn row(t: f64, uas: u32) -> FlightLogRow {
    FlightLogRow {
        t,
        uas,
        pos: PositionNed::new(1.5, -2.25, -100.0 / 3.0),
        vel: VelocityNed::new(0.1, 0.2, -2.94),
        acc: AccelNed::new(1e-7, -0.0, 3.0e-17),
        thrust_cmd: 25.4079,
        euler: Euler321::new(0.01, -0.02, 1e-300),
        pos_ref: PositionNed::new(0.0, -70.0, -33.0),
        wind: WindNed::new(4.0, -1.0 / 7.0, 0.05),
    }
}

fn write(rows: &[FlightLogRow]) -> String {
    let mut w = FlightLogWriter::new(Vec::new()).unwrap();
    w.write_rows(rows).unwrap();
    String::from_utf8(w.finish().unwrap()).unwrap()
}

#[test]
fn round_trip_is_exact() {
    let rows = vec![row(0.0, 0), row(0.0, 1), row(0.1, 0), row(0.1, 1)];
    let text = write(&rows);
    assert!(text.starts_with("t,uas,n,e,d,vn,ve,vd,an,ae,ad,thrust_cmd,roll,pitch,yaw,n_ref,e_ref,d_ref,wind_n,wind_e,wind_d\n"));
    assert!(text.lines().nth(3).unwrap().starts_with("0.1,0,1.5,-2.25,"));
    let log = FlightLog::parse(&text, "mem").unwrap();
    assert_eq!(log.rows, rows);
    assert_eq!(log.vehicles(), vec![0, 1]);
    assert_eq!(log.vehicle(1).count(), 2);
    assert_eq!(write(&log.rows), text);
}

#[test]
fn reordered_columns_and_extras_are_accepted() {
    let text = write(&[row(0.0, 0)]);
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let values: Vec<&str> = lines.next().unwrap().split(',').collect();
    let order: Vec<usize> = (0..header.len()).rev().collect();
    let h: Vec<&str> = order
        .iter()
        .map(|&i| header[i])
        .chain(["timestamp_us"])
        .collect();
    let v: Vec<&str> = order.iter().map(|&i| values[i]).chain(["123"]).collect();
    let text = format!("{}\r\n{}\r\n", h.join(","), v.join(","));
    assert_eq!(
        FlightLog::parse(&text, "px4").unwrap().rows,
        vec![row(0.0, 0)]
    );
}

#[test]
fn features_follow_the_paper() {
    let f = row(0.0, 0).features();
    assert_eq!(f.vd, -2.94f32);
    assert_eq!(f.dn, 1.5f32);
    assert_eq!(f.de, (-2.25f64 + 70.0) as f32);
    assert_eq!(f.thrust_cmd, 25.4079f32);
}

#[test]
fn errors_name_line_column_and_value() {
    let good = write(&[row(0.0, 0), row(0.1, 0)]);
    let header = good.lines().next().unwrap();
    let data = good.lines().nth(1).unwrap();
    let cases = [
        (String::new(), "empty"),
        (header.replace(",pitch", ""), "`pitch`"),
        (format!("{header},t\n"), "twice"),
        (
            format!("{header}\n{}\n", data.replacen("1.5", "abc", 1)),
            "m.csv:2: column `n` = `abc`",
        ),
        (
            format!("{header}\n{}\n", data.replacen("1.5", "NaN", 1)),
            "finite",
        ),
        (
            format!("{header}\n{}\n", data.replacen(",0,", ",-1,", 1)),
            "column `uas`",
        ),
        (format!("{header}\n{},9\n", data), "m.csv:2: 22 fields"),
        (
            format!("{header}\n{data}\n{data}\n"),
            "m.csv:3: uas 0 at t = 0",
        ),
    ];
    for (text, needle) in cases {
        let e = FlightLog::parse(&text, "m.csv").unwrap_err().to_string();
        assert!(e.contains(needle), "{needle}: {e}");
    }
    let e = FlightLog::read(std::path::Path::new("/nonexistent/x.csv"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/x.csv"), "{e}");
}

#[test]
fn columns_carry_the_feature_names_and_features_read_them() {
    let r = row(0.0, 0);
    let f = r.features().to_array();
    let values = r.values();
    for (k, name) in FeatureFrame::NAMES.iter().enumerate().take(LOGGED_FEATURES) {
        let col = COLUMNS.iter().position(|c| c == name).unwrap();
        assert_eq!(f[k], values[col - 2] as f32, "feature {name}");
    }
    assert_eq!(COLUMNS.len(), 21);
    assert!(!COLUMNS.contains(&"dn") && !COLUMNS.contains(&"de"));
}
