//! End-to-end tests of both backends. Independent truth: an independent XML parser
//! (`roxmltree`) for well-formedness and escaping, the `png` decoder for the raster, and
//! geometric facts (everything inside the figure, labels on distinct rows).

use std::io::Cursor;

use adcs_plot::{
    Axis, Figure, LegendPos, Marker, Panel, PlotError, RefLine, Rgb, Series, Shade, to_png, to_svg,
};

fn parse(svg: &str) -> roxmltree::Document<'_> {
    roxmltree::Document::parse(svg).expect("SVG must be well-formed XML")
}

/// Text of every `<text>` element, in document order.
fn texts(svg: &str) -> Vec<String> {
    parse(svg)
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect()
}

/// `(x, y, text)` of every `<text>` element.
fn placed_texts(svg: &str) -> Vec<(i64, i64, String)> {
    parse(svg)
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| {
            let num = |a: &str| n.attribute(a).and_then(|v| v.parse().ok()).unwrap_or(-1);
            (
                num("x"),
                num("y"),
                n.text().unwrap_or("").trim().to_string(),
            )
        })
        .collect()
}

/// Every vertex of every polyline and polygon.
fn vertices(svg: &str) -> Vec<(f64, f64)> {
    parse(svg)
        .descendants()
        .filter(|n| n.has_tag_name("polyline") || n.has_tag_name("polygon"))
        .filter_map(|n| n.attribute("points"))
        .flat_map(|p| {
            p.split_whitespace()
                .filter_map(|q| {
                    let (x, y) = q.split_once(',')?;
                    Some((x.parse().ok()?, y.parse().ok()?))
                })
                .collect::<Vec<_>>()
        })
        .collect()
}

fn decode(png: &[u8]) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(Cursor::new(png));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn allan_figure() -> Figure {
    let tau: Vec<f64> = (0..=30)
        .map(|k| 10f64.powf(-1.0 + k as f64 / 6.0))
        .collect();
    let adev: Vec<f64> = tau.iter().map(|t| 1e-4 / t.sqrt() + 2e-6).collect();
    let adev2: Vec<f64> = adev.iter().map(|a| 1.5 * a).collect();
    Figure::new(800, 600, "Gyro Allan deviation")
        .unwrap()
        .panel(
            Panel::new(
                Axis::log10("averaging time τ [s]"),
                Axis::log10("σ(τ) [rad/s]"),
            )
            .series(
                Series::new("gyro x", tau.clone(), adev)
                    .unwrap()
                    .marker(Marker::Circle),
            )
            .series(Series::new("gyro y", tau, adev2).unwrap().dashed())
            .ref_line(RefLine::vertical(1.0).unwrap().label("τ = 1 s")),
        )
}

#[test]
fn svg_is_well_formed_and_escapes_all_text() {
    let p = Panel::new(Axis::linear("x <a> & \"b\""), Axis::linear("y 'c'"))
        .title("panel <&>")
        .series(Series::new("s < 1 & t > 2", vec![0.0, 1.0], vec![0.0, 1.0]).unwrap())
        .shade(Shade::new(0.2, 0.4).unwrap().label("a&b"))
        .ref_line(RefLine::horizontal(0.5).unwrap().label("<req>"));
    let svg = to_svg(&Figure::new(500, 400, "fig & <title>").unwrap().panel(p)).unwrap();
    let t = texts(&svg);
    for want in [
        "fig & <title>",
        "panel <&>",
        "x <a> & \"b\"",
        "y 'c'",
        "s < 1 & t > 2",
        "a&b",
        "<req>",
    ] {
        assert!(t.iter().any(|s| s == want), "{want} missing from {t:?}");
    }
}

#[test]
fn svg_contains_title_labels_legend_and_decades() {
    let svg = to_svg(&allan_figure()).unwrap();
    let t = texts(&svg);
    for want in [
        "Gyro Allan deviation",
        "averaging time τ [s]",
        "σ(τ) [rad/s]",
        "gyro x",
        "gyro y",
        "τ = 1 s",
        "10⁻¹",
        "10⁰",
        "10⁴",
        "10⁻⁴",
    ] {
        assert!(t.iter().any(|s| s == want), "{want} missing from {t:?}");
    }
    // The embedded font is named, no system font is needed to lay out the text.
    assert!(svg.contains("font-family=\"DejaVu Sans, sans-serif\""));
}

#[test]
fn png_decodes_to_requested_size_and_is_not_blank() {
    let (w, h, px) = decode(&to_png(&allan_figure()).unwrap());
    assert_eq!((w, h), (800, 600));
    let white = px.chunks(3).filter(|c| c == &[255, 255, 255]).count();
    let total = (w * h) as usize;
    assert!(white < total * 99 / 100, "almost blank: {white}/{total}");
    assert!(white > total / 2, "mostly ink: {white}/{total}");
    // The series colour (Okabe–Ito blue) is present.
    assert!(px.chunks(3).any(|c| c == [0x00, 0x72, 0xB2]));
}

#[test]
fn rendering_is_deterministic() {
    let a = allan_figure();
    let b = allan_figure();
    assert_eq!(to_svg(&a).unwrap(), to_svg(&b).unwrap());
    assert_eq!(to_svg(&a).unwrap(), to_svg(&a).unwrap());
    assert_eq!(to_png(&a).unwrap(), to_png(&b).unwrap());
}

#[test]
fn nan_and_non_positive_points_are_skipped() {
    let x = vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
    let y = vec![1.0, 2.0, f64::NAN, 3.0, f64::INFINITY, -5.0];
    let p = Panel::new(Axis::linear("x"), Axis::log10("y"))
        .series(Series::new("s", x, y).unwrap().marker(Marker::Square));
    assert_eq!(p.unplottable_points(), 3);
    let svg = to_svg(&Figure::new(400, 300, "").unwrap().panel(p)).unwrap();
    let lower = svg.to_lowercase();
    assert!(!lower.contains("nan") && !lower.contains("inf"));
}

#[test]
fn empty_series_and_empty_figure_render() {
    let p = Panel::new(Axis::linear("x"), Axis::log10("y"))
        .series(Series::new("nothing yet", Vec::<f64>::new(), Vec::<f64>::new()).unwrap());
    let fig = Figure::new(300, 200, "empty").unwrap().panel(p);
    let svg = to_svg(&fig).unwrap();
    assert!(texts(&svg).iter().any(|s| s == "nothing yet"));
    let (w, h, _) = decode(&to_png(&fig).unwrap());
    assert_eq!((w, h), (300, 200));
    let bare = Figure::new(120, 80, "").unwrap();
    parse(&to_svg(&bare).unwrap());
    decode(&to_png(&bare).unwrap());
}

#[test]
fn tiny_figures_render_without_panic() {
    for (w, h) in [(1, 1), (5, 3), (30, 20), (170, 120)] {
        let fig = allan_figure();
        let small = Figure::new(w, h, "t")
            .unwrap()
            .panel(fig.panels()[0].clone());
        parse(&to_svg(&small).unwrap());
        assert_eq!(decode(&to_png(&small).unwrap()).0, w);
    }
}

#[test]
fn fixed_range_clips_all_geometry_to_the_figure() {
    let x: Vec<f64> = (0..40).map(|k| k as f64 * 0.1 - 1.0).collect();
    let y: Vec<f64> = x.iter().map(|v| 1e6 * v).collect();
    let lo: Vec<f64> = y.iter().map(|v| v - 1e7).collect();
    let hi: Vec<f64> = y.iter().map(|v| v + 1e7).collect();
    let p = Panel::new(
        Axis::linear("x").with_range(0.0, 1.0).unwrap(),
        Axis::linear("y").with_range(-1.0, 1.0).unwrap(),
    )
    .series(Series::new("s", x, y).unwrap().band(lo, hi).unwrap())
    .shade(Shade::new(-5.0, 0.5).unwrap());
    let svg = to_svg(&Figure::new(400, 300, "").unwrap().panel(p)).unwrap();
    let v = vertices(&svg);
    assert!(!v.is_empty());
    for (x, y) in v {
        assert!(
            (0.0..=400.0).contains(&x) && (0.0..=300.0).contains(&y),
            "({x}, {y})"
        );
    }
}

#[test]
fn shade_labels_never_share_a_place() {
    // Five narrow bands at nearly the same x: their labels go on four rows; a fifth has no
    // room. A wide band's label slides right within it, onto the first row.
    let mut p = Panel::new(Axis::linear("t"), Axis::linear("y"))
        .series(Series::new("", vec![0.0, 10.0], vec![0.0, 1.0]).unwrap())
        .legend(LegendPos::None);
    for (k, name) in [
        "a1 detumbling",
        "a20 regulation",
        "a41 ready",
        "a42 no power",
        "a12 survival",
    ]
    .iter()
    .enumerate()
    {
        let x = 1.0 + 0.01 * k as f64;
        p = p.shade(
            Shade::new(x, x + 0.5)
                .unwrap()
                .label(*name)
                .color(Rgb::ORANGE),
        );
    }
    let svg = to_svg(&Figure::new(600, 300, "").unwrap().panel(p)).unwrap();
    let placed: Vec<(i64, i64, String)> = placed_texts(&svg)
        .into_iter()
        .filter(|(_, _, t)| t.starts_with('a'))
        .collect();
    assert_eq!(placed.len(), 4, "{placed:?}");
    let mut ys: Vec<i64> = placed.iter().map(|p| p.1).collect();
    ys.dedup();
    assert_eq!(ys.len(), 4, "{placed:?}");

    let wide = Panel::new(Axis::linear("t"), Axis::linear("y"))
        .series(Series::new("", vec![0.0, 10.0], vec![0.0, 1.0]).unwrap())
        .legend(LegendPos::None)
        .shade(Shade::new(1.0, 1.2).unwrap().label("a1 first"))
        .shade(Shade::new(1.05, 9.0).unwrap().label("a41 wide"));
    let svg = to_svg(&Figure::new(600, 300, "").unwrap().panel(wide)).unwrap();
    let placed: Vec<(i64, i64, String)> = placed_texts(&svg)
        .into_iter()
        .filter(|(_, _, t)| t.starts_with('a'))
        .collect();
    assert_eq!(placed.len(), 2, "{placed:?}");
    assert_eq!(placed[0].1, placed[1].1, "same row: {placed:?}");
    assert!(placed[1].0 > placed[0].0 + 40, "slid right: {placed:?}");
}

#[test]
fn named_ticks_replace_numbers() {
    let p = Panel::new(
        Axis::linear("t"),
        Axis::linear("").with_ticks([(0.5, "gyro".to_string()), (2.0, "star tracker".into())]),
    )
    .series(
        Series::new("", vec![0.0, 1.0], vec![0.0, 2.5])
            .unwrap()
            .step(),
    );
    let svg = to_svg(&Figure::new(500, 300, "").unwrap().panel(p)).unwrap();
    let t = texts(&svg);
    assert!(t.iter().any(|s| s == "gyro") && t.iter().any(|s| s == "star tracker"));
    assert!(!t.iter().any(|s| s == "2.5"), "{t:?}");
}

#[test]
fn bad_input_is_rejected_with_named_fields() {
    for (w, h) in [(0, 100), (100, 0), (adcs_plot::MAX_DIMENSION_PX + 1, 10)] {
        let e = Figure::new(w, h, "x").unwrap_err();
        assert!(matches!(e, PlotError::BadSize { .. }), "{e}");
        assert!(e.to_string().contains("width_px"));
    }
    let e = Series::new("att", vec![1.0, 2.0], vec![1.0]).unwrap_err();
    assert_eq!(
        e,
        PlotError::LengthMismatch {
            series: "att".into(),
            field: "y",
            expected: 2,
            got: 1
        }
    );
    let e = Series::new("b", vec![1.0], vec![1.0])
        .unwrap()
        .band(vec![0.0], vec![])
        .unwrap_err();
    assert!(matches!(
        e,
        PlotError::LengthMismatch {
            field: "band upper",
            ..
        }
    ));
    for (lo, hi) in [
        (1.0, 1.0),
        (2.0, 1.0),
        (f64::NAN, 1.0),
        (0.0, f64::INFINITY),
    ] {
        assert!(matches!(
            Axis::linear("a").with_range(lo, hi),
            Err(PlotError::BadRange { .. })
        ));
    }
    let e = Axis::log10("σ").with_range(0.0, 1.0).unwrap_err();
    assert!(
        e.to_string().contains("log10") && e.to_string().contains("'σ'"),
        "{e}"
    );
    assert!(Axis::log10("σ").with_range(1e-9, 1.0).is_ok());
    assert!(matches!(
        Figure::new(10, 10, "").unwrap().grid(0, 2),
        Err(PlotError::BadGrid { rows: 0, cols: 2 })
    ));
    assert!(matches!(
        RefLine::horizontal(f64::NAN),
        Err(PlotError::NonFinite { .. })
    ));
    assert!(matches!(
        Shade::new(f64::INFINITY, 0.0),
        Err(PlotError::NonFinite { .. })
    ));
    for w in [0.0, -1.0, f64::NAN, 51.0] {
        assert!(matches!(
            Series::new("s", vec![], vec![]).unwrap().width_px(w),
            Err(PlotError::BadLineWidth { .. })
        ));
    }
}
