//! Figures are drawn from the data: one scan line per run, every label in the legend, stable bytes.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use handey_render::{Fill, Panel, Sheet};
use handey_scanline::{Frame, Polygon, Region};

fn sample() -> Sheet {
    let frame = Frame::new([-0.05, -0.04], 0.001, 100, 80).unwrap();
    let a = Region::rect(100, 80, 10, 10, 40, 30);
    let b = Region::rect(100, 80, 50, 5, 60, 70);
    let mut p = Panel::new("C-space slice 3", frame);
    p.region("C-space obstacle", &a.union(&b), Fill::ScanLines("#a03030"))
        .region(
            "grasp candidates",
            &Region::rect(100, 80, 70, 40, 80, 50),
            Fill::Solid("#30a030"),
        )
        .outline("face", &Polygon::rect([-0.01, -0.01], [0.01, 0.01]), "#000")
        .path("approach", &[[0.0, 0.0], [0.02, 0.03]], "#1060c0")
        .marker("grasp point", [0.0, 0.0], "#1060c0");
    Sheet::new("test", 2).with_panel(p.clone()).with_panel(p)
}

#[test]
fn one_scan_line_per_run_and_a_legend_entry_per_label() {
    let svg = sample().to_svg();
    let region = Region::rect(100, 80, 10, 10, 40, 30).union(&Region::rect(100, 80, 50, 5, 60, 70));
    let lines = svg.matches("<line").count();
    // Two panels, each: runs as lines + one scale bar line.
    assert_eq!(lines, 2 * (region.run_count() + 1));
    for label in [
        "C-space obstacle",
        "grasp candidates",
        "face",
        "approach",
        "grasp point",
    ] {
        assert!(
            svg.matches(label).count() >= 2,
            "{label} missing from the legend"
        );
    }
    assert!(svg.contains("cell 1 mm"));
}

#[test]
fn output_is_deterministic() {
    assert_eq!(sample().to_svg(), sample().to_svg());
}

#[test]
fn y_axis_points_up() {
    // A single cell in the top row must be drawn near the top of the plot (small SVG y).
    let frame = Frame::new([0.0, 0.0], 0.01, 10, 10).unwrap();
    let mut p = Panel::new("top", frame);
    p.region(
        "top row",
        &Region::rect(10, 10, 0, 9, 1, 10),
        Fill::Solid("#000"),
    );
    let svg = Sheet::new("t", 1).with_panel(p).to_svg();
    // Plot height 360 px, cell 36 px: the top row's rectangle starts at y = 0.
    let rect = svg
        .split('<')
        .find(|e| e.starts_with("rect") && e.contains("fill=\"#000\""))
        .expect("the cell is drawn");
    assert!(rect.contains("y=\"0\""), "{rect}");
    assert!(rect.contains("height=\"36\""), "{rect}");
}
