//! Refusals: epochs and heights outside each model's range, bad inputs, model names.

use adcs_geomag::{Geodetic, GeomagError, Model, ModelKind};

fn pos(h_m: f64) -> Geodetic {
    Geodetic::from_degrees(10.0, 20.0, h_m)
}

/// (model, published first epoch, last epoch, lowest height m, highest height m).
fn published_ranges() -> Vec<(&'static Model, f64, f64, f64, f64)> {
    vec![
        (Model::wmm2015().unwrap(), 2015.0, 2020.0, -1e3, 850e3),
        (Model::wmm2015v2().unwrap(), 2015.0, 2020.0, -1e3, 850e3),
        (Model::wmm2025().unwrap(), 2025.0, 2030.0, -1e3, 850e3),
        (Model::igrf14().unwrap(), 1900.0, 2030.0, -1e3, 6000e3),
    ]
}

#[test]
fn epochs_outside_the_validity_interval_are_refused_with_model_value_and_range() {
    for (model, t0, t1, _, _) in published_ranges() {
        let mid = 0.5 * (t0 + t1);
        assert!(model.field_ned(&pos(0.0), t0).is_ok(), "{}", model.name());
        assert!(model.field_ned(&pos(0.0), t1).is_ok(), "{}", model.name());
        for bad in [t0 - 1e-6, t1 + 1e-6, t1 + 10.0] {
            let err = model.field_ned(&pos(0.0), bad).unwrap_err();
            assert!(matches!(err, GeomagError::EpochOutOfRange { .. }), "{err}");
            let msg = err.to_string();
            assert!(msg.contains(model.name()), "{msg}");
            assert!(msg.contains(&format!("{bad}")), "{msg}");
            assert!(msg.contains(&format!("{t0:.1}..={t1:.1}")), "{msg}");
            assert!(
                model
                    .field_ecef(&adcs_geomag::geodetic_to_ecef(&pos(0.0)), bad)
                    .is_err()
            );
            assert!(model.field_and_rate_ned(&pos(0.0), bad).is_err());
        }
        assert!(model.field_ned(&pos(0.0), mid).is_ok());
    }
}

#[test]
fn heights_outside_the_range_are_refused_with_model_value_and_range() {
    for (model, t0, _, h_lo, h_hi) in published_ranges() {
        assert!(model.field_ned(&pos(h_lo), t0).is_ok());
        assert!(model.field_ned(&pos(h_hi), t0).is_ok());
        for bad in [h_lo - 1.0, h_hi + 1.0] {
            let err = model.field_ned(&pos(bad), t0).unwrap_err();
            assert!(matches!(err, GeomagError::HeightOutOfRange { .. }), "{err}");
            let msg = err.to_string();
            assert!(
                msg.contains(model.name()) && msg.contains(&format!("{bad} m")),
                "{msg}"
            );
            assert!(msg.contains(&format!("{h_lo} m..={h_hi} m")), "{msg}");
            let r = adcs_geomag::geodetic_to_ecef(&pos(bad));
            assert!(matches!(
                model.field_ecef(&r, t0),
                Err(GeomagError::HeightOutOfRange { .. })
            ));
        }
    }
}

#[test]
fn dipole_keeps_its_source_validity() {
    let wmm = Model::wmm2025().unwrap();
    assert!(matches!(
        Model::tilted_dipole(wmm, 2019.5),
        Err(GeomagError::EpochOutOfRange { .. })
    ));
    let d = Model::tilted_dipole(wmm, 2025.5).unwrap();
    assert_eq!(d.kind(), ModelKind::Dipole);
    assert_eq!(d.degree(), 1);
    assert_eq!(d.validity(), wmm.validity());
    assert!(d.field_ned(&pos(0.0), 2031.0).is_err());
    assert!(d.field_ned(&pos(900e3), 2026.0).is_err());
}

#[test]
fn bad_inputs_are_refused() {
    let m = Model::wmm2025().unwrap();
    assert!(matches!(
        m.field_ned(&pos(0.0), f64::NAN),
        Err(GeomagError::NonFinite {
            field: "epoch_year",
            ..
        })
    ));
    let nan_lat = Geodetic::new(f64::NAN, 0.0, 0.0);
    assert!(matches!(
        m.field_ned(&nan_lat, 2026.0),
        Err(GeomagError::NonFinite {
            field: "lat_rad",
            ..
        })
    ));
    let inf_h = Geodetic::new(0.0, 0.0, f64::INFINITY);
    assert!(matches!(
        m.field_ned(&inf_h, 2026.0),
        Err(GeomagError::NonFinite {
            field: "height_m",
            ..
        })
    ));
    let lat_deg_by_mistake = Geodetic::new(45.0, 0.0, 0.0);
    assert!(matches!(
        m.field_ned(&lat_deg_by_mistake, 2026.0),
        Err(GeomagError::LatitudeOutOfRange { .. })
    ));
    let r = nalgebra::Vector3::new(7e6, f64::NAN, 0.0);
    assert!(matches!(
        m.field_ecef(&r, 2026.0),
        Err(GeomagError::NonFinite {
            field: "r_ecef_m.y",
            ..
        })
    ));
    assert!(m.field_ecef(&nalgebra::Vector3::zeros(), 2026.0).is_err());
    assert!(matches!(
        m.truncated(0),
        Err(GeomagError::InvalidDegree { .. })
    ));
    assert!(matches!(
        m.truncated(13),
        Err(GeomagError::InvalidDegree { .. })
    ));
    assert_eq!(m.truncated(12).unwrap().degree(), 12);
    assert_eq!(Model::igrf14().unwrap().degree(), 13);
}

#[test]
fn model_kind_parses_from_lowercase_names_and_serde() {
    for kind in ModelKind::ALL {
        assert_eq!(kind.name().parse::<ModelKind>().unwrap(), kind);
        let json = format!("\"{}\"", kind.name());
        assert_eq!(serde_json::from_str::<ModelKind>(&json).unwrap(), kind);
        assert_eq!(serde_json::to_string(&kind).unwrap(), json);
    }
    let err = "WMM2025".parse::<ModelKind>().unwrap_err();
    assert!(err.to_string().contains("`WMM2025`") && err.to_string().contains("wmm2015v2"));
    assert!(serde_json::from_str::<ModelKind>("\"wmm2020\"").is_err());
}

#[test]
fn from_kind_builds_every_model_and_checks_the_epoch() {
    let cases = [
        (ModelKind::Wmm2015, 2019.5, "WMM-2015"),
        (ModelKind::Wmm2015v2, 2019.5, "WMM-2015v2"),
        (ModelKind::Wmm2025, 2026.0, "WMM-2025"),
        (ModelKind::Igrf14, 1950.0, "IGRF-14"),
        (ModelKind::Dipole, 2019.5, "dipole(IGRF-14 @ 2019.5)"),
    ];
    for (kind, t, name) in cases {
        let m = Model::from_kind(kind, t).unwrap();
        assert_eq!(m.kind(), kind);
        assert_eq!(m.name(), name);
        assert!(m.field_ned(&pos(500e3), t).is_ok());
    }
    // The thesis mission epoch (July 2019) with WMM2025 must fail at set-up.
    assert!(matches!(
        Model::from_kind(ModelKind::Wmm2025, 2019.5),
        Err(GeomagError::EpochOutOfRange { .. })
    ));
    assert!(Model::from_kind(ModelKind::Dipole, 2031.0).is_err());
}

#[test]
fn embedded_files_have_the_published_epochs_and_degrees() {
    for (m, t0, degree) in [
        (Model::wmm2015().unwrap(), 2015.0, 12),
        (Model::wmm2015v2().unwrap(), 2015.0, 12),
        (Model::wmm2025().unwrap(), 2025.0, 12),
        (Model::igrf14().unwrap(), 1900.0, 13),
    ] {
        assert_eq!(m.validity().epoch_min_year, t0, "{}", m.name());
        assert_eq!(m.degree(), degree, "{}", m.name());
    }
}

#[test]
fn the_ecef_height_check_agrees_with_the_geodetic_height_near_both_limits() {
    // field_ecef skips the geodetic conversion when the whole shell [r − a, r − b] is valid;
    // across the 21 km band where that shortcut cannot decide, and on either side of it, the
    // verdict must be the geodetic height's, at the equator, mid-latitude and the pole.
    for (model, t0, _, h_lo, h_hi) in published_ranges() {
        for lat_deg in [0.0, 30.0, 60.0, 89.9, 90.0] {
            for limit in [h_lo, h_hi] {
                for step in -60..=60 {
                    let h = limit + f64::from(step) * 500.0 + 0.25;
                    let r =
                        adcs_geomag::geodetic_to_ecef(&Geodetic::from_degrees(lat_deg, 20.0, h));
                    let expect = (h_lo..=h_hi).contains(&h);
                    let got = model.field_ecef(&r, t0);
                    assert_eq!(
                        got.is_ok(),
                        expect,
                        "{} lat {lat_deg} h {h}: {got:?}",
                        model.name()
                    );
                }
            }
        }
    }
}
