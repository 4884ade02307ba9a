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
    // Two panels, each: runs as lines, one scale bar line, the legend's scan-line swatch (three
    // lines) and its path swatch (one line).
    assert_eq!(lines, 2 * (region.run_count() + 1 + 3 + 1));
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

/// Panels read back: axes and ticks, the up arrow, outlines at a pose, the legend's swatches,
/// small regions made visible.
mod panels {
    use handey_render::{Fill, Panel, Sheet, Stroke};
    use handey_scanline::{Frame, Polygon, Region};

    /// 100 × 80 cells of 1 mm from (-0.05, -0.04): 3.6 px per mm, plot 360 × 288 px.
    fn frame() -> Frame {
        Frame::new([-0.05, -0.04], 0.001, 100, 80).unwrap()
    }

    const PX_PER_M: f64 = 3600.0;

    /// Plot pixels of a point of the frame (inside the plot group).
    fn px(p: [f64; 2]) -> (f64, f64) {
        ((p[0] + 0.05) * PX_PER_M, 288.0 - (p[1] + 0.04) * PX_PER_M)
    }

    fn attr<'a>(tag: &'a str, name: &str) -> &'a str {
        let key = format!(" {name}=\"");
        let start = tag
            .find(&key)
            .unwrap_or_else(|| panic!("no {name} in {tag}"))
            + key.len();
        &tag[start..start + tag[start..].find('"').unwrap()]
    }

    fn num(tag: &str, name: &str) -> f64 {
        attr(tag, name).parse().unwrap()
    }

    /// The start tags of the elements `<{element}` with `class="{class}"`.
    fn tags<'a>(svg: &'a str, element: &str, class: &str) -> Vec<&'a str> {
        svg.split(&format!("<{element} "))
            .skip(1)
            .map(|t| &t[..t.find('>').unwrap()])
            .filter(|t| t.contains(&format!("class=\"{class}\"")))
            .collect()
    }

    /// The legend entries' texts, in order.
    fn legend(svg: &str) -> Vec<String> {
        svg.split("class=\"legend-entry\"")
            .skip(1)
            .map(|e| {
                let t = &e[e.find("<text").unwrap()..];
                let t = &t[t.find('>').unwrap() + 1..];
                t[..t.find("</text>").unwrap()].trim().to_string()
            })
            .collect()
    }

    #[test]
    fn axes_have_unit_labels_and_round_ticks_in_the_frame() {
        let mut p = Panel::new("axes", frame());
        p.axes("x (m, grasp frame)", "y (m, grasp frame)");
        let svg = Sheet::new("t", 1).with_panel(p).to_svg();
        assert_eq!(svg.matches("class=\"axis-label\"").count(), 2);
        assert!(svg.contains("x (m, grasp frame)") && svg.contains("y (m, grasp frame)"));
        // x from -0.05 to 0.05, y from -0.04 to 0.04: ticks every 0.02 m.
        let labels: Vec<&str> = svg
            .split("class=\"tick-label\"")
            .skip(1)
            .map(|t| t[t.find('>').unwrap() + 1..t.find("</text>").unwrap()].trim())
            .collect();
        assert_eq!(
            labels,
            [
                "-0.04", "-0.02", "0.00", "0.02", "0.04", "-0.04", "-0.02", "0.00", "0.02", "0.04"
            ]
        );
        // Each tick sits where its value is: x ticks at the bottom, y ticks at the left.
        let ticks = tags(&svg, "line", "tick");
        assert_eq!(ticks.len(), 10);
        for (k, t) in ticks.iter().enumerate() {
            let v = -0.04 + 0.02 * (k % 5) as f64;
            if k < 5 {
                assert!((num(t, "x1") - px([v, 0.0]).0).abs() < 0.01, "{t}");
                assert_eq!(num(t, "y1"), 288.0, "{t}");
            } else {
                assert!((num(t, "y1") - px([0.0, v]).1).abs() < 0.01, "{t}");
                assert_eq!(num(t, "x1"), 0.0, "{t}");
            }
        }
    }

    #[test]
    fn the_up_arrow_points_along_the_given_direction() {
        let arrow = |d: [f64; 2]| {
            let mut p = Panel::new("up", frame());
            p.up_arrow_labelled(d, "world z");
            let svg = Sheet::new("t", 1).with_panel(p).to_svg();
            let group = svg.split("class=\"up-arrow\"").nth(1).unwrap().to_string();
            assert!(group.contains("world z"), "{group}");
            group
        };
        for d in [[0.0, 1.0], [1.0, 0.0], [-0.6, -0.8]] {
            let g = arrow(d);
            let line = &g[g.find("<line").unwrap()..];
            let (dx, dy) = (
                num(line, "x2") - num(line, "x1"),
                num(line, "y2") - num(line, "y1"),
            );
            let n = dx.hypot(dy);
            // Screen y is down: the arrow's direction is (dx, -dy).
            assert!(
                (dx / n - d[0]).abs() < 1e-3 && (-dy / n - d[1]).abs() < 1e-3,
                "{d:?}: {line}"
            );
        }
        // Up nearly along the plane's normal: a dot, said so.
        let g = arrow([0.05, 0.1]);
        assert!(!g.contains("<line") && g.contains("(⟂ plane)"), "{g}");
    }

    #[test]
    fn an_outline_at_a_pose_is_the_polygon_turned_and_moved() {
        // A gripper-like footprint: two finger pads and a body, in the gripper's own frame.
        let fingers = Polygon::new(vec![
            vec![
                [0.006, -0.002],
                [0.008, -0.002],
                [0.008, 0.002],
                [0.006, 0.002],
            ],
            vec![
                [-0.008, -0.002],
                [-0.006, -0.002],
                [-0.006, 0.002],
                [-0.008, 0.002],
            ],
        ]);
        let body = Polygon::rect([-0.01, -0.012], [0.01, -0.002]);
        let pose = [0.01, -0.005, std::f64::consts::FRAC_PI_2];
        let mut p = Panel::new("gripper", frame());
        p.outline_at("gripper fingers", &fingers, pose, "#202020", Stroke::Solid)
            .outline_at("gripper body", &body, pose, "#606060", Stroke::Dashed);
        let svg = Sheet::new("t", 1).with_panel(p).to_svg();
        let outlines = tags(&svg, "polyline", "outline");
        assert_eq!(outlines.len(), 3, "one per ring");
        let expected: Vec<Vec<[f64; 2]>> = fingers
            .rings
            .iter()
            .chain(&body.rings)
            .map(|ring| {
                // Turned by 90°: (x, y) -> (-y, x), then moved.
                ring.iter()
                    .map(|&[x, y]| [pose[0] - y, pose[1] + x])
                    .collect()
            })
            .collect();
        for (tag, ring) in outlines.iter().zip(&expected) {
            let got: Vec<(f64, f64)> = attr(tag, "points")
                .split_whitespace()
                .map(|xy| {
                    let (x, y) = xy.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect();
            assert_eq!(got.len(), ring.len() + 1, "closed ring");
            for (g, &w) in got.iter().zip(ring.iter().chain(ring.first())) {
                let w = px(w);
                assert!(
                    (g.0 - w.0).abs() <= 0.006 && (g.1 - w.1).abs() <= 0.006,
                    "{g:?} vs {w:?}"
                );
            }
        }
        assert!(outlines[2].contains("stroke-dasharray"));
        assert_eq!(legend(&svg), ["gripper fingers", "gripper body"]);
    }

    #[test]
    fn every_colour_drawn_has_a_legend_swatch_the_white_background_first() {
        let mut p = Panel::new("legend", frame());
        p.background("free")
            .region(
                "obstacles",
                &Region::rect(100, 80, 0, 0, 100, 20),
                Fill::ScanLines("#b03030"),
            )
            .region(
                "grasp points",
                &Region::rect(100, 80, 40, 40, 60, 50),
                Fill::Solid("#2a9d3a"),
            )
            .region("nothing", &Region::empty(100, 80), Fill::Solid("#123456"))
            .outline(
                "grasp face",
                &Polygon::rect([-0.01, -0.01], [0.01, 0.01]),
                "#202020",
            )
            .path("approach path", &[[0.0, 0.0], [0.02, 0.01]], "#1f6fc0")
            .marker("grasp point", [0.0, 0.0], "#d07a10");
        let svg = Sheet::new("t", 1).with_panel(p).to_svg();
        assert_eq!(
            legend(&svg),
            [
                "free",
                "obstacles",
                "grasp points",
                "nothing (none)",
                "grasp face",
                "approach path",
                "grasp point"
            ]
        );
        let entries: Vec<&str> = svg.split("class=\"legend-entry\"").skip(1).collect();
        // The free swatch is white; the scan-line swatch is drawn with lines of its colour.
        assert!(entries[0].contains("fill=\"white\""), "{}", entries[0]);
        assert!(entries[1].matches("<line").count() == 3 && entries[1].contains("#b03030"));
        for (entry, colour) in entries[2..]
            .iter()
            .zip(["#2a9d3a", "#123456", "#202020", "#1f6fc0", "#d07a10"])
        {
            assert!(
                entry[..entry.find("</g>").unwrap()].contains(colour),
                "{colour}: {entry}"
            );
        }
    }

    #[test]
    fn a_small_region_is_drawn_over_the_marker_on_it_and_ringed() {
        // Three cells (3.6 px each) under the chosen grasp's marker.
        let few = Region::rect(100, 80, 50, 40, 53, 41);
        let mut p = Panel::new("small", frame());
        p.region("grasp points", &few, Fill::Solid("#2a9d3a"))
            .marker("chosen grasp", [0.0015, 0.0005], "#202020");
        let svg = Sheet::new("t", 1).with_panel(p).to_svg();
        let marker = svg.find("class=\"marker\"").unwrap();
        let small = svg.find("class=\"small-region\"").expect("emphasised");
        assert!(small > marker, "drawn after (above) the marker");
        let ring = tags(&svg, "circle", "halo");
        assert_eq!(ring.len(), 1);
        let (cx, cy) = px([0.0015, 0.0005]);
        assert!((num(ring[0], "cx") - cx).abs() < 0.01 && (num(ring[0], "cy") - cy).abs() < 0.01);
        assert!(num(ring[0], "r") >= 9.0);
        assert_eq!(legend(&svg)[0], "grasp points (3 cells, ringed)");
        // A large region is not emphasised.
        let mut p = Panel::new("large", frame());
        p.region(
            "grasp points",
            &Region::rect(100, 80, 0, 0, 50, 40),
            Fill::Solid("#2a9d3a"),
        );
        let svg = Sheet::new("t", 1).with_panel(p).to_svg();
        assert!(!svg.contains("small-region") && legend(&svg) == ["grasp points"]);
    }

    #[test]
    fn a_region_outline_follows_the_cell_edges_and_has_a_swatch() {
        // A 2 × 3-cell rectangle with one cell missing: its boundary edges only.
        let r = Region::rect(100, 80, 10, 10, 12, 13)
            .difference(&Region::rect(100, 80, 11, 12, 12, 13));
        let mut p = Panel::new("outline", frame());
        p.region("gripper free", &r, Fill::Outline("#1f6fc0"));
        let svg = Sheet::new("t", 1).with_panel(p).to_svg();
        let group = &svg[svg.find("class=\"region-outline\"").unwrap()..];
        let d = attr(&group[group.find("<path").unwrap()..], "d");
        // Sum of the segment lengths = the perimeter: 2 + 3 + 1 + 1 + 1 + 2 cells.
        let mut total = 0.0;
        let (mut x, mut y) = (0.0f64, 0.0f64);
        let mut rest = d;
        while let Some(c) = rest.chars().next() {
            let end = rest[1..]
                .find(['M', 'H', 'V'])
                .map_or(rest.len(), |i| i + 1);
            let args: Vec<f64> = rest[1..end]
                .split(' ')
                .map(|v| v.parse().unwrap())
                .collect();
            match c {
                'M' => (x, y) = (args[0], args[1]),
                'H' => {
                    total += (args[0] - x).abs();
                    x = args[0];
                }
                'V' => {
                    total += (args[0] - y).abs();
                    y = args[0];
                }
                _ => panic!("{c}"),
            }
            rest = &rest[end..];
        }
        assert!((total - 10.0 * 3.6).abs() < 1e-6, "{total}: {d}");
        // Every segment lies on the cell grid: corners of the region's cells.
        let (x0, y0) = px([-0.04, -0.03]);
        assert!(d.starts_with(&format!("M{x0:.0} {y0:.0}")), "{d}");
        let entry = svg.split("class=\"legend-entry\"").nth(1).unwrap();
        assert!(entry.contains("stroke=\"#1f6fc0\"") && entry.contains("fill=\"white\""));
        assert_eq!(legend(&svg), ["gripper free"]);
    }

    #[test]
    fn panels_map_pixels_back_to_metres_and_carry_several_up_arrows() {
        let mut p = Panel::new("both", frame());
        p.up_arrow_labelled([0.0, 1.0], "up at pickup")
            .up_arrow_labelled([0.6, -0.8], "up at putdown");
        let svg = Sheet::new("t", 1).with_panel(p).to_svg();
        let plot = tags(&svg, "g", "plot")[0];
        assert_eq!(attr(plot, "data-origin"), "-0.05 -0.04");
        assert_eq!(num(plot, "data-px-per-m"), PX_PER_M);
        assert_eq!(num(plot, "data-height"), 288.0);
        let arrows = tags(&svg, "g", "up-arrow");
        assert_eq!(arrows.len(), 2);
        assert_eq!(attr(arrows[0], "data-direction"), "0 1");
        assert_eq!(attr(arrows[1], "data-direction"), "0.6 -0.8");
        assert!(svg.contains("up at pickup") && svg.contains("up at putdown"));
        // The second arrow sits below the first.
        let cy: Vec<f64> = svg
            .split("class=\"up-arrow\"")
            .skip(1)
            .map(|g| num(&g[g.find("<circle").unwrap()..], "cy"))
            .collect();
        assert!(cy[1] > cy[0] + 30.0, "{cy:?}");
    }

    #[test]
    fn a_sheet_caption_is_wrapped_under_the_title() {
        let words = "the gripper collides with the block at every candidate grasp ".repeat(8);
        let mut sheet = Sheet::new("t", 1);
        sheet.caption(words.clone());
        sheet.push(Panel::new("p", frame()));
        let svg = sheet.to_svg();
        let lines: Vec<&str> = svg
            .split("class=\"caption\"")
            .skip(1)
            .map(|t| {
                let t = &t[t.find('>').unwrap() + 1..];
                t[..t.find("</text>").unwrap()].trim()
            })
            .collect();
        assert!(lines.len() >= 3, "{lines:?}");
        assert_eq!(lines.join(" "), words.trim());
        // The panels start below the caption.
        let y: f64 = svg
            .split("class=\"panel\" transform=\"translate(")
            .nth(1)
            .map(|t| {
                t[t.find(',').unwrap() + 1..t.find(')').unwrap()]
                    .parse()
                    .unwrap()
            })
            .unwrap();
        assert!(y >= 40.0 + 16.0 * lines.len() as f64, "{y}");
    }

    #[test]
    fn panels_with_axes_are_laid_out_wider_without_overlap() {
        let mut p = Panel::new("a", frame());
        p.axes("x (m)", "y (m)").up_arrow([0.0, 1.0]);
        let sheet = Sheet::new("t", 2).with_panel(p.clone()).with_panel(p);
        let svg = sheet.to_svg();
        let xs: Vec<f64> = svg
            .split("class=\"panel\" transform=\"translate(")
            .skip(1)
            .map(|t| t[..t.find(',').unwrap()].parse().unwrap())
            .collect();
        assert_eq!(xs.len(), 2);
        assert!(xs[1] - xs[0] >= 360.0 + 50.0, "{xs:?}");
        let width: f64 = svg
            .split("width=\"")
            .nth(1)
            .and_then(|t| t.split('"').next())
            .unwrap()
            .parse()
            .unwrap();
        assert!(width >= xs[1] + 410.0, "{width} {xs:?}");
    }
}

/// The 3-D HTML view: embedded JSON round-trips, bad input is named, the page draws in Chromium.
mod view3d {
    use handey_render::{RenderError, View3d};
    use proptest::prelude::*;

    /// An axis-aligned box from `lo` to `hi`: 8 vertices (bit 0 = x, bit 1 = y, bit 2 = z at
    /// `hi`) and 12 triangles, counter-clockwise seen from outside.
    fn cuboid(lo: [f64; 3], hi: [f64; 3]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let v = (0..8)
            .map(|i| {
                [
                    if i & 1 == 0 { lo[0] } else { hi[0] },
                    if i & 2 == 0 { lo[1] } else { hi[1] },
                    if i & 4 == 0 { lo[2] } else { hi[2] },
                ]
            })
            .collect();
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let t = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        (v, t)
    }

    #[test]
    fn cuboid_triangles_face_outward() {
        let (v, t) = cuboid([0.0, 0.0, 0.0], [1.0, 2.0, 3.0]);
        let c = [0.5, 1.0, 1.5];
        for tri in t {
            let [a, b, d] = tri.map(|i| v[i as usize]);
            let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let e2 = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
            let n = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            let out = (0..3).map(|k| n[k] * (a[k] - c[k])).sum::<f64>();
            assert!(out > 0.0, "{tri:?} faces inward");
        }
    }

    /// A table, a part, an obstacle and an arm-like link (48 visible triangles), a path, a marker, and a hidden
    /// layer with one more cube.
    fn sample() -> View3d {
        let mut view = View3d::new("two cubes & a <path>");
        let scene = view.layer("scene", true);
        let robot = view.layer("robot at grasp (pickup)", true);
        let hidden = view.layer("robot at start", false);
        let (v, t) = cuboid([-0.4, -0.4, -0.02], [0.4, 0.4, 0.0]);
        view.mesh(scene, "table", &v, &t, "#a08060", 1.0).unwrap();
        let (v, t) = cuboid([0.1, 0.1, 0.0], [0.16, 0.16, 0.06]);
        view.mesh(scene, "part", &v, &t, "#b03030", 1.0).unwrap();
        // On the table's far corner: its lower half is hidden when the table top's two big
        // triangles are depth-sorted whole.
        let (v, t) = cuboid([-0.38, -0.38, 0.0], [-0.3, -0.3, 0.15]);
        view.mesh(scene, "obstacle", &v, &t, "#808080", 1.0)
            .unwrap();
        let (v, t) = cuboid([-0.05, -0.05, 0.0], [0.05, 0.05, 0.5]);
        view.mesh(robot, "link 1", &v, &t, "#6070a0", 0.6).unwrap();
        let (v, t) = cuboid([-0.3, 0.2, 0.0], [-0.2, 0.3, 0.4]);
        view.mesh(hidden, "link 1", &v, &t, "#6070a0", 1.0).unwrap();
        view.polyline(
            robot,
            "gripper path",
            &[[0.0, 0.0, 0.55], [0.13, 0.13, 0.3], [0.13, 0.13, 0.1]],
            "#1060c0",
        )
        .unwrap();
        view.marker(robot, "grasp", [0.13, 0.13, 0.03], "#108010")
            .unwrap();
        view
    }

    #[test]
    fn the_page_is_self_contained_and_escapes_the_title() {
        let html = sample().to_html();
        for external in ["http:", "https:", "src=", "href=", "@import", "url("] {
            assert!(!html.contains(external), "page refers to {external}");
        }
        assert!(html.contains("<title>two cubes &amp; a &lt;path&gt;</title>"));
        let json = handey_testkit::view3d_json(&html);
        assert_eq!(json["title"], "two cubes & a <path>");
        assert_eq!(json["layers"][2]["name"], "robot at start");
        assert_eq!(json["layers"][2]["visible"], false);
        assert_eq!(json["meshes"].as_array().unwrap().len(), 5);
        assert_eq!(json["meshes"][3]["opacity"].as_f64(), Some(0.6));
        assert_eq!(json["markers"][0]["label"], "grasp");
        assert_eq!(
            handey_testkit::floats(&json["markers"][0]["point"]),
            [0.13, 0.13, 0.03]
        );
        assert_eq!(sample().visible_triangle_count(), 48);
    }

    #[test]
    fn bad_input_names_the_item_and_what_is_wrong() {
        let mut view = View3d::new("t");
        let l = view.layer("scene", true);
        let (v, t) = cuboid([0.0; 3], [1.0; 3]);
        let err = view
            .mesh(l, "gripper body", &v, &[[0, 1, 2], [0, 8, 1]], "#000", 1.0)
            .unwrap_err();
        assert_eq!(
            err,
            RenderError::TriangleIndexOutOfRange {
                mesh: "gripper body".into(),
                triangle: 1,
                vertex: 8,
                vertex_count: 8
            }
        );
        assert!(err.to_string().contains("gripper body"), "{err}");
        let err = view.mesh(l, "part", &v, &t, "red", 1.0).unwrap_err();
        assert!(matches!(err, RenderError::BadColour { .. }), "{err:?}");
        assert!(err.to_string().contains("#rrggbb"), "{err}");
        let err = view.mesh(l, "part", &v, &t, "#fff", 1.5).unwrap_err();
        assert!(matches!(err, RenderError::BadOpacity { .. }), "{err:?}");
        let err = view.mesh(l, "part", &v, &t, "#fff", f64::NAN).unwrap_err();
        assert!(matches!(err, RenderError::BadOpacity { .. }), "{err:?}");
        let err = view
            .polyline(l, "path", &[[0.0; 3], [0.0, f64::INFINITY, 0.0]], "#123456")
            .unwrap_err();
        assert_eq!(
            err,
            RenderError::NonFiniteCoordinate {
                kind: "polyline",
                name: "path".into(),
                index: 1,
                axis: 'y',
                value: f64::INFINITY
            }
        );
        let err = view.polyline(l, "path", &[], "#123456").unwrap_err();
        assert!(matches!(err, RenderError::EmptyPolyline { .. }), "{err:?}");
        let other = View3d::new("other").layer("a", true);
        let mut empty = View3d::new("no layers");
        let err = empty.marker(other, "m", [0.0; 3], "#000").unwrap_err();
        assert!(matches!(
            err,
            RenderError::UnknownLayer {
                layer: 0,
                layer_count: 0,
                ..
            }
        ));
        // Nothing bad was stored.
        assert!(
            handey_testkit::view3d_json(&view.to_html())["meshes"]
                .as_array()
                .unwrap()
                .is_empty()
        );
    }

    fn arb_mesh() -> impl Strategy<Value = (Vec<[f64; 3]>, Vec<[u32; 3]>)> {
        prop::collection::vec(prop::array::uniform3(-20.0..20.0f64), 1..30).prop_flat_map(|v| {
            let n = v.len() as u32;
            let tris = prop::collection::vec(prop::array::uniform3(0..n), 0..40);
            (Just(v), tris)
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn embedded_json_holds_exactly_the_rounded_geometry(
            (v, t) in arb_mesh(),
            opacity in 0.0..=1.0f64,
        ) {
            let mut view = View3d::new("p");
            let l = view.layer("scene", true);
            view.mesh(l, "m", &v, &t, "#AbCdEf", opacity).unwrap();
            let html = view.to_html();
            prop_assert_eq!(&html, &view.clone().to_html());
            let json = handey_testkit::view3d_json(&html);
            let mesh = &json["meshes"][0];
            prop_assert_eq!(&mesh["colour"], "#abcdef");
            let got = handey_testkit::floats(&mesh["vertices"]);
            prop_assert_eq!(got.len(), 3 * v.len());
            for (g, want) in got.iter().zip(v.iter().flatten()) {
                // Within half a tenth of a millimetre and on the 0.1 mm grid.
                prop_assert!((g - want).abs() <= 0.5e-4 + 1e-12, "{} vs {}", g, want);
                prop_assert!((g * 1e4 - (g * 1e4).round()).abs() < 1e-6, "{} off grid", g);
            }
            let idx: Vec<u64> = mesh["triangles"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_u64().unwrap())
                .collect();
            let want: Vec<u64> = t.iter().flatten().map(|&i| u64::from(i)).collect();
            prop_assert_eq!(idx, want);
            prop_assert_eq!(view.visible_triangle_count(), t.len());
        }

        #[test]
        fn the_first_bad_index_is_reported(
            (v, mut t) in arb_mesh(),
            at in any::<prop::sample::Index>(),
            corner in 0..3usize,
            excess in 0..5u32,
        ) {
            t.push([0, 0, 0]);
            let k = at.index(t.len());
            t[k][corner] = v.len() as u32 + excess;
            // Reference: scan in order for the first index not below the vertex count.
            let (tri, vertex) = t
                .iter()
                .enumerate()
                .find_map(|(i, f)| f.iter().find(|&&x| x as usize >= v.len()).map(|&x| (i, x)))
                .unwrap();
            let mut view = View3d::new("p");
            let l = view.layer("scene", true);
            let err = view.mesh(l, "m", &v, &t, "#000", 1.0).unwrap_err();
            prop_assert_eq!(err, RenderError::TriangleIndexOutOfRange {
                mesh: "m".into(), triangle: tri, vertex, vertex_count: v.len()
            });
        }
    }

    /// Writes `html` to a file (and to `HANDEY_VIEW3D_OUT`, if set, to keep it) and loads it
    /// in headless Chromium at URL fragment `fragment`: the `<body ...>` tag after the scripts
    /// ran, or `None` when the test `test` is skipped for want of Chromium (said on stderr).
    fn headless_body_tag(test: &str, html: &str, fragment: &str) -> Option<String> {
        let chromium = handey_testkit::require_chromium_or_skip(test)?;
        let dir = tempfile::tempdir().unwrap();
        let page = dir.path().join("view.html");
        std::fs::write(&page, html).unwrap();
        if let Some(out) = std::env::var_os("HANDEY_VIEW3D_OUT") {
            std::fs::write(out, html).unwrap();
        }
        Some(handey_testkit::headless_body_tag_with(
            &chromium, &page, fragment,
        ))
    }

    use handey_testkit::attribute;

    #[test]
    fn the_page_draws_every_visible_triangle_in_headless_chromium() {
        let view = sample();
        let Some(body) = headless_body_tag(
            "the_page_draws_every_visible_triangle_in_headless_chromium",
            &view.to_html(),
            "",
        ) else {
            return;
        };
        assert_eq!(attribute(&body, "data-render"), Some("ok"), "{body}");
        // 4 visible cuboids × 12 triangles; the hidden layer's cuboid is not drawn.
        assert_eq!(attribute(&body, "data-triangles"), Some("48"), "{body}");
        assert_eq!(view.visible_triangle_count(), 48);
        let filled: usize = attribute(&body, "data-filled").unwrap().parse().unwrap();
        assert!(filled > 0, "{body}");
    }

    #[test]
    fn orbit_pan_zoom_layer_toggle_and_reset_redraw_without_error() {
        // Drive the page's handlers, then record the triangle count of the next frame.
        let script = r##"<script>
(function () {
  var c = document.getElementById("view");
  function mouse(target, type, x, y, shift) {
    target.dispatchEvent(new MouseEvent(type, { clientX: x, clientY: y, button: 0,
      shiftKey: shift, bubbles: true, cancelable: true }));
  }
  mouse(c, "mousedown", 300, 300, false); mouse(window, "mousemove", 380, 260, false);
  mouse(window, "mouseup", 380, 260, false);
  mouse(c, "mousedown", 300, 300, true); mouse(window, "mousemove", 280, 330, true);
  mouse(window, "mouseup", 280, 330, true);
  c.dispatchEvent(new WheelEvent("wheel", { deltaY: 240, bubbles: true, cancelable: true }));
  var scene = document.querySelector("#legend input");
  scene.checked = false; scene.dispatchEvent(new Event("change"));
  document.getElementById("reset").click();
  setTimeout(function () { document.body.dataset.after = document.body.dataset.triangles; }, 200);
})();
</script>
</body>"##;
        // Headless Chromium does not promise animation frames before --dump-dom; timers run on
        // its virtual clock, so the page's requestAnimationFrame is mapped onto setTimeout.
        let raf = "<script>window.requestAnimationFrame = function (cb) { \
                   return setTimeout(function () { cb(performance.now()); }, 16); };</script>\n\
                   <script id=\"handey-view3d-data\"";
        let html = sample()
            .to_html()
            .replacen("<script id=\"handey-view3d-data\"", raf, 1)
            .replacen("</body>", script, 1);
        assert!(html.contains("window.requestAnimationFrame = "));
        let Some(body) = headless_body_tag(
            "orbit_pan_zoom_layer_toggle_and_reset_redraw_without_error",
            &html,
            "",
        ) else {
            return;
        };
        assert_eq!(attribute(&body, "data-render"), Some("ok"), "{body}");
        // With "scene" hidden only the robot layer's link (12 triangles) is left.
        assert_eq!(attribute(&body, "data-after"), Some("12"), "{body}");
    }

    /// The colour (r, g, b) of the canvas pixel the camera target projects to in the first
    /// frame: the centre of the free viewport the page reports in `data-camera`.
    fn centre_pixel(test: &str, view: &View3d) -> Option<[u8; 3]> {
        let probe = r#"<script>
(function () {
  var c = document.getElementById("view"), dpr = window.devicePixelRatio || 1;
  var vp = JSON.parse(document.body.dataset.camera).viewport;
  var x = Math.round(dpr * (vp[0] + vp[2]) / 2), y = Math.round(dpr * (vp[1] + vp[3]) / 2);
  var p = c.getContext("2d").getImageData(x, y, 1, 1).data;
  document.body.dataset.centre = p[0] + "," + p[1] + "," + p[2];
})();
</script>
</body>"#;
        let body = headless_body_tag(test, &view.to_html().replacen("</body>", probe, 1), "")?;
        assert_eq!(attribute(&body, "data-render"), Some("ok"), "{body}");
        let rgb: Vec<u8> = attribute(&body, "data-centre")
            .unwrap_or_else(|| panic!("no probe result: {body}"))
            .split(',')
            .map(|x| x.parse().unwrap())
            .collect();
        Some([rgb[0], rgb[1], rgb[2]])
    }

    #[test]
    fn the_nearer_of_two_cubes_on_the_view_axis_is_the_one_seen() {
        // The camera looks at the origin from azimuth 40°, elevation 28°; one cube sits
        // towards the camera, one away from it.
        let (az, el) = (40f64.to_radians(), 28f64.to_radians());
        let e = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
        let cube = |sign: f64| {
            let c = e.map(|x| sign * 0.3 * x);
            cuboid(c.map(|x| x - 0.1), c.map(|x| x + 0.1))
        };
        for near_first in [true, false] {
            let mut view = View3d::new("occlusion");
            let l = view.layer("cubes", true);
            let (near, far) = (cube(1.0), cube(-1.0));
            let order = if near_first {
                [(&near, "#d00000", "near"), (&far, "#0000d0", "far")]
            } else {
                [(&far, "#0000d0", "far"), (&near, "#d00000", "near")]
            };
            for ((v, t), colour, name) in order {
                view.mesh(l, name, v, t, colour, 1.0).unwrap();
            }
            view.look_at([0.0; 3], e.map(|x| 1.5 * x)).unwrap();
            let Some([r, g, b]) = centre_pixel(
                "the_nearer_of_two_cubes_on_the_view_axis_is_the_one_seen",
                &view,
            ) else {
                return;
            };
            assert!(
                r > 40 && g < 10 && b < 10,
                "near_first {near_first}: centre is {r},{g},{b}, want the near (red) cube"
            );
        }
    }

    #[test]
    fn a_script_error_is_reported_not_ok() {
        // Break the canvas before the view's script runs: its first frame must fail.
        let html = sample().to_html().replacen(
            "<canvas id=\"view\"></canvas>",
            "<canvas id=\"view\"></canvas><script>CanvasRenderingContext2D.prototype.fill = \
             function () { throw new Error(\"injected failure\"); };</script>",
            1,
        );
        let Some(body) = headless_body_tag("a_script_error_is_reported_not_ok", &html, "") else {
            return;
        };
        let render = attribute(&body, "data-render").unwrap_or("");
        assert!(render.starts_with("error: "), "{body}");
        assert!(render.contains("injected failure"), "{body}");
    }

    /// Unit vector of azimuth `az_deg` (from +x about +z) and elevation `el_deg`.
    fn direction(az_deg: f64, el_deg: f64) -> [f64; 3] {
        let (az, el) = (az_deg.to_radians(), el_deg.to_radians());
        [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()]
    }

    fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }

    fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }

    /// The page's camera frame for eye direction `e` (unit, target → eye): forward, right, up.
    fn camera_frame(e: [f64; 3]) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let f = e.map(|x| -x);
        let r = cross(f, [0.0, 0.0, 1.0]);
        let n = dot(r, r).sqrt();
        let r = r.map(|x| x / n);
        (f, r, cross(r, f))
    }

    fn number(body: &str, name: &str) -> f64 {
        attribute(body, name)
            .unwrap_or_else(|| panic!("no {name}: {body}"))
            .parse()
            .unwrap()
    }

    #[test]
    fn a_large_table_seen_from_5_cm_is_clipped_at_the_near_plane_not_dropped() {
        let (v, t) = cuboid([-1.0, -1.0, -0.04], [1.0, 1.0, 0.0]);
        let mut view = View3d::new("zoomed in");
        let l = view.layer("scene", true);
        view.mesh(l, "table", &v, &t, "#a3a3a0", 1.0).unwrap();
        let e = direction(-60.0, 25.0);
        let eye = e.map(|x| 0.05 * x);
        view.look_at([0.0; 3], eye).unwrap();
        // Independently: the near plane is at a thousandth of the eye distance; a triangle
        // counts when a vertex is in front of it, and needs clipping when one is behind.
        let (f, _, _) = camera_frame(e);
        let near = 0.05e-3;
        let depth = |i: u32| {
            let p = v[i as usize];
            dot([p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]], f)
        };
        let in_front = t
            .iter()
            .filter(|tri| tri.iter().any(|&i| depth(i) >= near))
            .count();
        let straddling = t
            .iter()
            .filter(|tri| {
                tri.iter().any(|&i| depth(i) >= near) && tri.iter().any(|&i| depth(i) < near)
            })
            .count();
        assert!(
            straddling >= 2,
            "the test needs the top face to cross the near plane"
        );
        let Some(body) = headless_body_tag(
            "a_large_table_seen_from_5_cm_is_clipped_at_the_near_plane_not_dropped",
            &view.to_html(),
            "",
        ) else {
            return;
        };
        assert_eq!(attribute(&body, "data-render"), Some("ok"), "{body}");
        assert_eq!(number(&body, "data-triangles") as usize, in_front, "{body}");
        // The top face's two triangles face the camera and cross the near plane.
        assert_eq!(attribute(&body, "data-clipped"), Some("2"), "{body}");
        // The table top fills the whole window below the camera (its far edge is above the
        // window's top edge): both its triangles coloured pixels, nearly every pixel covered.
        assert!(number(&body, "data-filled") >= 2.0, "{body}");
        assert!(number(&body, "data-covered") > 0.95, "{body}");
    }

    /// A long bar along y and a marker: the fitted default view.
    fn bar_scene() -> (View3d, Vec<[f64; 3]>) {
        let (v, t) = cuboid([0.3, -0.6, 0.0], [0.5, 0.6, 0.1]);
        let mut view = View3d::new("bar");
        let l = view.layer("scene", true);
        view.mesh(l, "bar", &v, &t, "#4e79a7", 1.0).unwrap();
        view.marker(l, "tip", [0.4, 0.6, 0.2], "#111111").unwrap();
        let mut points = v;
        points.push([0.4, 0.6, 0.2]);
        (view, points)
    }

    #[test]
    fn the_default_view_is_oblique_never_end_on_and_from_the_hinted_side() {
        let azimuth = |view: &View3d| {
            let json = handey_testkit::view3d_json(&view.to_html());
            let d = handey_testkit::floats(&json["camera"]["direction"]);
            assert!(json["camera"]["target"].is_null(), "fitted, not fixed");
            (d[1].atan2(d[0]).to_degrees(), d[2].asin().to_degrees())
        };
        // A square scene: azimuth -60°, elevation 25°.
        let (v, t) = cuboid([0.0; 3], [1.0, 1.0, 0.2]);
        let mut square = View3d::new("square");
        let l = square.layer("scene", true);
        square.mesh(l, "slab", &v, &t, "#888", 1.0).unwrap();
        let (az, el) = azimuth(&square);
        assert!(
            (az + 60.0).abs() < 1e-3 && (el - 25.0).abs() < 1e-3,
            "{az} {el}"
        );
        // The bar is long in y: -60° is only 30° off its axis, so the view turns to 35° off.
        let (mut bar, _) = bar_scene();
        let (az, _) = azimuth(&bar);
        assert!((az + 55.0).abs() < 1e-3, "{az}");
        // From a robot standing at -x: 50° beside the direction towards it, still 35° or more
        // off the bar's axis.
        bar.default_view_from([-0.5, 0.0, -0.6]).unwrap();
        let (az, _) = azimuth(&bar);
        assert!((az - 130.0).abs() < 1e-3, "{az}");
        let off_axis = (az - 90.0).rem_euclid(180.0);
        assert!((35.0 - 1e-6..=145.0 + 1e-6).contains(&off_axis), "{az}");
    }

    #[test]
    fn the_fitted_view_shows_all_the_geometry_in_the_free_viewport() {
        let (view, points) = bar_scene();
        let Some(body) = headless_body_tag(
            "the_fitted_view_shows_all_the_geometry_in_the_free_viewport",
            &view.to_html(),
            "",
        ) else {
            return;
        };
        assert_eq!(attribute(&body, "data-render"), Some("ok"), "{body}");
        let camera = handey_testkit::attribute_json(&body, "data-camera");
        let target = handey_testkit::floats(&camera["target"]);
        let (az, el) = (
            camera["azimuth"].as_f64().unwrap(),
            camera["elevation"].as_f64().unwrap(),
        );
        let dist = camera["distance"].as_f64().unwrap();
        let vp = handey_testkit::floats(&camera["viewport"]);
        // The legend panel is on the left: the free viewport starts right of it.
        assert!(vp[0] > 100.0 && vp[2] > vp[0] + 200.0, "{vp:?}");
        let e = direction(az.to_degrees(), el.to_degrees());
        let (f, r, u) = camera_frame(e);
        let eye: Vec<f64> = (0..3).map(|k| target[k] + dist * e[k]).collect();
        let focal = 0.5 * (vp[3] - vp[1]) / 22.5f64.to_radians().tan();
        let (cx, cy) = (0.5 * (vp[0] + vp[2]), 0.5 * (vp[1] + vp[3]));
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &points {
            let d = [p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]];
            let z = dot(d, f);
            let (x, y) = (cx + dot(d, r) * focal / z, cy - dot(d, u) * focal / z);
            assert!(z > 0.0, "{p:?} behind the camera");
            assert!(
                x >= vp[0] && x <= vp[2] && y >= vp[1] && y <= vp[3],
                "{p:?} at ({x}, {y}) outside the viewport {vp:?}"
            );
            lo = [lo[0].min(x), lo[1].min(y)];
            hi = [hi[0].max(x), hi[1].max(y)];
        }
        // Fitted: the geometry spans most of the viewport in one direction, centred.
        let span = ((hi[0] - lo[0]) / (vp[2] - vp[0])).max((hi[1] - lo[1]) / (vp[3] - vp[1]));
        assert!(span > 0.7, "spans only {span} of the viewport");
        assert!(
            ((lo[0] + hi[0]) / 2.0 - cx).abs() < 0.05 * (vp[2] - vp[0]),
            "{lo:?} {hi:?}"
        );
        assert!(
            ((lo[1] + hi[1]) / 2.0 - cy).abs() < 0.05 * (vp[3] - vp[1]),
            "{lo:?} {hi:?}"
        );
    }

    #[test]
    fn labels_of_coincident_markers_do_not_overlap() {
        let mut view = View3d::new("crowded");
        let l = view.layer("path", true);
        let (v, t) = cuboid([-0.2, -0.2, -0.02], [0.2, 0.2, 0.0]);
        view.mesh(l, "table", &v, &t, "#a3a3a0", 1.0).unwrap();
        let labels = [
            "approach point",
            "grasp (pickup)",
            "grasp (putdown)",
            "departure point",
            "start",
            "final",
            "a much longer label than the others",
            "x",
        ];
        for (i, label) in labels.iter().enumerate() {
            let p = [0.001 * i as f64, 0.0, 0.05];
            view.marker(l, label, p, "#111111").unwrap();
        }
        view.polyline(
            l,
            "to_final",
            &[[0.1, 0.1, 0.2], [0.0, 0.0, 0.05]],
            "#e377c2",
        )
        .unwrap();
        let Some(body) = headless_body_tag(
            "labels_of_coincident_markers_do_not_overlap",
            &view.to_html(),
            "",
        ) else {
            return;
        };
        assert_eq!(attribute(&body, "data-render"), Some("ok"), "{body}");
        assert_eq!(attribute(&body, "data-labels"), Some("9"), "{body}");
        assert_eq!(attribute(&body, "data-label-overlaps"), Some("0"), "{body}");
    }

    #[test]
    fn names_notes_and_titles_cannot_inject_markup_or_script() {
        let evil = [
            r#"<img src=x onerror="document.body.dataset.pwned='img'">"#,
            r#"</script><script>document.body.dataset.pwned='script'</script>"#,
            r#"<!--<script>document.body.dataset.pwned='comment'</script>"#,
        ];
        let mut view = View3d::new(evil[0]);
        let (v, t) = cuboid([0.0; 3], [0.1; 3]);
        for (i, name) in evil.iter().enumerate() {
            let l = view.layer(name, true);
            view.mesh(l, name, &v, &t, "#808080", 1.0).unwrap();
            view.marker(l, name, [0.05, 0.05, 0.1 + 0.01 * i as f64], "#111")
                .unwrap();
            view.note(name, name);
        }
        let html = view.to_html();
        let Some(body) = headless_body_tag(
            "names_notes_and_titles_cannot_inject_markup_or_script",
            &html,
            "",
        ) else {
            return;
        };
        assert_eq!(attribute(&body, "data-render"), Some("ok"), "{body}");
        assert_eq!(attribute(&body, "data-pwned"), None, "{body}");
        // The names arrive intact as text.
        let json = handey_testkit::view3d_json(&html);
        assert_eq!(json["layers"][1]["name"], evil[1]);
    }

    #[test]
    fn the_url_fragment_sets_the_camera_and_the_page_reports_notes_and_highlights() {
        let (v, t) = cuboid([-0.1; 3], [0.1; 3]);
        let mut view = View3d::new("why not");
        let l = view.layer("scene", true);
        view.mesh(l, "post", &v, &t, "#8494a8", 1.0).unwrap();
        view.mesh(l, "table", &v, &t, "#a3a3a0", 1.0).unwrap();
        view.highlight(l, "post", "#e00000").unwrap();
        view.note("rejected pairs", "faces 0-1: the gripper hits `post`");
        view.note("rejected pairs", "faces 2-3: out of reach");
        let Some(body) = headless_body_tag(
            "the_url_fragment_sets_the_camera_and_the_page_reports_notes_and_highlights",
            &view.to_html(),
            "#eye=0.5,-0.3,0.4&target=0,0,0.1",
        ) else {
            return;
        };
        assert_eq!(attribute(&body, "data-render"), Some("ok"), "{body}");
        assert_eq!(attribute(&body, "data-notes"), Some("2"), "{body}");
        let highlighted = handey_testkit::attribute_json(&body, "data-highlighted");
        assert_eq!(highlighted, serde_json::json!(["post"]), "{body}");
        let camera = handey_testkit::attribute_json(&body, "data-camera");
        let target = handey_testkit::floats(&camera["target"]);
        assert_eq!(target, [0.0, 0.0, 0.1], "{body}");
        let want = (0.25f64 + 0.09 + 0.09).sqrt();
        assert!(
            (camera["distance"].as_f64().unwrap() - want).abs() < 1e-6,
            "{body}"
        );
        let el = camera["elevation"].as_f64().unwrap();
        assert!((el - (0.3 / want).asin()).abs() < 1e-6, "{body}");
    }

    #[test]
    fn a_highlighted_mesh_is_drawn_in_its_highlight_colour() {
        let (v, t) = cuboid([-0.1; 3], [0.1; 3]);
        let mut view = View3d::new("collision");
        let l = view.layer("robot", true);
        view.mesh(l, "link 3", &v, &t, "#8494a8", 1.0).unwrap();
        assert_eq!(view.highlight(l, "link 3", "#f00"), Ok(1));
        let err = view.highlight(l, "link 4", "#f00").unwrap_err();
        assert_eq!(
            err,
            RenderError::UnknownMesh {
                layer: "robot".into(),
                name: "link 4".into()
            }
        );
        assert!(err.to_string().contains("link 4"), "{err}");
        let json = handey_testkit::view3d_json(&view.to_html());
        assert_eq!(json["meshes"][0]["highlight"], "#ff0000");
        assert_eq!(json["meshes"][0]["colour"], "#8494a8");
        view.look_at([0.0; 3], direction(30.0, 40.0).map(|x| 1.0 * x))
            .unwrap();
        let Some([r, g, b]) =
            centre_pixel("a_highlighted_mesh_is_drawn_in_its_highlight_colour", &view)
        else {
            return;
        };
        assert!(
            r > 80 && g < 10 && b < 10,
            "centre is {r},{g},{b}, want red"
        );
    }
}

/// The 3-D view's animations: validation, the timeline's state read back at URL fragments.
mod view3d_animation {
    use handey_render::{Keyframe, Pose3d, RenderError, View3d};
    use handey_testkit::{attribute, attribute_json, floats};

    /// A 0.1 m cube centred on (0.05, 0, 0) of its own frame (so that rotations move its
    /// centroid): 8 vertices, 12 triangles facing out.
    fn cube() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let v = (0..8)
            .map(|i| {
                let s = |bit: usize| if i & bit == 0 { -0.05 } else { 0.05 };
                [0.05 + s(1), s(2), s(4)]
            })
            .collect();
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let t = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        (v, t)
    }

    const P1: [f64; 3] = [0.0, 0.0, 0.1];
    const P2: [f64; 3] = [0.4, 0.2, 0.3];

    /// A table, and a part hidden at t = 0 (approach), shown at P1 from t = 1 (lift-off),
    /// at P2 turned 90° about z at t = 2 (transit), hidden from t = 3 (released); a second
    /// animation keeps it at (1, 1, 1).
    fn pick_and_place() -> View3d {
        let mut view = View3d::new("pick and place");
        let scene = view.layer("scene", true);
        let (v, t) = cube();
        view.mesh(scene, "table", &v, &t, "#a3a3a0", 1.0).unwrap();
        let motion = view.layer("motion", true);
        let part = view
            .animated_mesh(motion, "part (held)", &v, &t, "#e8762b", 1.0)
            .unwrap();
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let frames = vec![
            Keyframe::labelled("approach"),
            Keyframe::labelled("lift-off").pose(part, Pose3d::from_translation(P1)),
            Keyframe::labelled("transit").pose(part, Pose3d::new(P2, [0.0, 0.0, h, h])),
            Keyframe::labelled("released"),
        ];
        view.animation("pick and place", &[0.0, 1.0, 2.0, 3.0], frames)
            .unwrap();
        let still = vec![Keyframe::new().pose(part, Pose3d::from_translation([1.0; 3]))];
        view.animation("parked", &[0.0], still).unwrap();
        view
    }

    #[test]
    fn bad_animations_are_refused_with_the_item() {
        let mut view = pick_and_place();
        let (v, t) = cube();
        let l = view.layer("more", true);
        let m = view.animated_mesh(l, "m", &v, &t, "#000", 1.0).unwrap();
        let ok = Pose3d::IDENTITY;
        let err = |times: &[f64], frames: Vec<Keyframe>| {
            View3d::clone(&view)
                .animation("a", times, frames)
                .unwrap_err()
        };
        assert_eq!(
            err(&[0.0, 1.0], vec![Keyframe::new()]),
            RenderError::KeyframeCount {
                animation: "a".into(),
                times: 2,
                keyframes: 1
            }
        );
        assert!(matches!(
            err(&[], vec![]),
            RenderError::KeyframeCount { .. }
        ));
        assert_eq!(
            err(&[0.0, 0.0], vec![Keyframe::new(), Keyframe::new()]),
            RenderError::BadKeyframeTime {
                animation: "a".into(),
                index: 1,
                time: 0.0
            }
        );
        assert!(matches!(
            err(&[f64::NAN], vec![Keyframe::new()]),
            RenderError::BadKeyframeTime { index: 0, .. }
        ));
        let zero = Pose3d::new([0.0; 3], [0.0; 4]);
        let e = err(&[0.0], vec![Keyframe::new().pose(m, zero)]);
        assert!(
            matches!(&e, RenderError::BadPose { mesh, keyframe: 0, .. } if mesh == "m"),
            "{e:?}"
        );
        assert!(e.to_string().contains("quaternion"), "{e}");
        let e = err(&[0.0], vec![Keyframe::new().pose(m, ok).pose(m, ok)]);
        assert!(matches!(e, RenderError::BadPose { .. }), "{e:?}");
        let far = Pose3d::from_translation([0.0, f64::INFINITY, 0.0]);
        assert!(matches!(
            err(&[0.0], vec![Keyframe::new().pose(m, far)]),
            RenderError::BadPose { .. }
        ));
        let mut other = View3d::new("other");
        let ol = other.layer("l", true);
        let foreign = other.animated_mesh(ol, "f", &v, &t, "#000", 1.0).unwrap();
        let foreign = [
            foreign,
            other.animated_mesh(ol, "g", &v, &t, "#000", 1.0).unwrap(),
        ];
        let mut small = View3d::new("small");
        let sl = small.layer("l", true);
        small
            .animated_mesh(sl, "only", &v, &t, "#000", 1.0)
            .unwrap();
        assert_eq!(
            small
                .animation("a", &[0.0], vec![Keyframe::new().pose(foreign[1], ok)])
                .unwrap_err(),
            RenderError::UnknownAnimatedMesh {
                animation: "a".into(),
                keyframe: 0,
                mesh: 1,
                mesh_count: 1
            }
        );
        assert_eq!(
            view.animation("parked", &[0.0], vec![Keyframe::new()]),
            Err(RenderError::DuplicateAnimation {
                animation: "parked".into()
            })
        );
        // Nothing bad was stored: still the two animations.
        let json = handey_testkit::view3d_json(&view.to_html());
        assert_eq!(json["animations"].as_array().unwrap().len(), 2);
    }

    #[test]
    fn the_json_holds_the_keyframes_and_padded_poses() {
        let mut view = pick_and_place();
        // A mesh added after the animations is hidden in them (null poses).
        let (v, t) = cube();
        let l = view.layer("late", true);
        view.animated_mesh(l, "late", &v, &t, "#000", 1.0).unwrap();
        let json = handey_testkit::view3d_json(&view.to_html());
        let a = &json["animations"][0];
        assert_eq!(a["name"], "pick and place");
        assert_eq!(floats(&a["times"]), [0.0, 1.0, 2.0, 3.0]);
        assert_eq!(a["labels"][1], "lift-off");
        let poses = a["poses"].as_array().unwrap();
        assert!(poses[0][0].is_null() && poses[3][0].is_null());
        assert_eq!(floats(&poses[1][0]), [0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 1.0]);
        // Quaternions on the 10⁻⁶ grid.
        let h = (std::f64::consts::FRAC_1_SQRT_2 * 1e6).round() / 1e6;
        assert_eq!(floats(&poses[2][0]), [0.4, 0.2, 0.3, 0.0, 0.0, h, h]);
        assert!(
            poses
                .iter()
                .all(|row| row.as_array().unwrap().len() == 2 && row[1].is_null())
        );
        assert_eq!(json["animated"][0]["name"], "part (held)");
        // The static table only: the part is hidden at the first time.
        assert_eq!(view.visible_triangle_count(), 12);
    }

    /// The `<body>` tag of `view`'s page at URL fragment `fragment`, or `None` when skipped.
    fn at(test: &str, view: &View3d, fragment: &str) -> Option<String> {
        let chromium = handey_testkit::require_chromium_or_skip(test)?;
        let dir = tempfile::tempdir().unwrap();
        let page = dir.path().join("view.html");
        std::fs::write(&page, view.to_html()).unwrap();
        let body = handey_testkit::headless_body_tag_with(&chromium, &page, fragment);
        assert_eq!(attribute(&body, "data-render"), Some("ok"), "{body}");
        Some(body)
    }

    fn assert_near(got: &serde_json::Value, want: [f64; 3], what: &str) {
        let got = floats(got);
        assert!(
            got.iter().zip(want).all(|(g, w)| (g - w).abs() < 1e-6),
            "{what}: {got:?}, want {want:?}"
        );
    }

    #[test]
    fn the_slider_time_from_the_url_poses_and_shows_the_held_part() {
        const TEST: &str = "the_slider_time_from_the_url_poses_and_shows_the_held_part";
        let view = pick_and_place();
        // t = 0.5: before lift-off the part is hidden; only the table is drawn.
        let Some(body) = at(TEST, &view, "#t=0.5") else {
            return;
        };
        assert_eq!(attribute(&body, "data-t"), Some("0.5"), "{body}");
        assert_eq!(
            attribute(&body, "data-keyframe-label"),
            Some("approach"),
            "{body}"
        );
        assert_eq!(attribute(&body, "data-triangles"), Some("12"), "{body}");
        let state = attribute_json(&body, "data-animated");
        assert_eq!(state[0]["name"], "part (held)");
        assert_eq!(state[0]["shown"], false);
        // t = 1.5: halfway from P1 to P2, turned 45°: the centroid (0.05 m off the origin
        // along the part's x) is turned with it.
        let body = at(TEST, &view, "#t=1.5").unwrap();
        assert_eq!(attribute(&body, "data-animation"), Some("pick and place"));
        assert_eq!(attribute(&body, "data-keyframe"), Some("1"));
        assert_eq!(attribute(&body, "data-keyframe-label"), Some("lift-off"));
        assert_eq!(attribute(&body, "data-triangles"), Some("24"), "{body}");
        let state = attribute_json(&body, "data-animated");
        assert_eq!(state[0]["shown"], true);
        let mid = [0.2, 0.1, 0.2];
        assert_near(&state[0]["position"], mid, "position at 1.5");
        let c = 0.05 * std::f64::consts::FRAC_1_SQRT_2;
        assert_near(
            &state[0]["centroid"],
            [mid[0] + c, mid[1] + c, mid[2]],
            "centroid at 1.5",
        );
        // t = 2.5: hidden from t = 3 on, so it stays at the transit pose until then.
        let body = at(TEST, &view, "#t=2.5").unwrap();
        let state = attribute_json(&body, "data-animated");
        assert_near(&state[0]["position"], P2, "position at 2.5");
        assert_near(
            &state[0]["centroid"],
            [P2[0], P2[1] + 0.05, P2[2]],
            "centroid at 2.5",
        );
        // Past the end: clamped to t = 3, released (hidden).
        let body = at(TEST, &view, "#t=99").unwrap();
        assert_eq!(attribute(&body, "data-t"), Some("3"));
        assert_eq!(attribute_json(&body, "data-animated")[0]["shown"], false);
        // The other animation, by name.
        let body = at(TEST, &view, "#anim=parked&t=0").unwrap();
        assert_eq!(attribute(&body, "data-animation"), Some("parked"));
        assert_near(
            &attribute_json(&body, "data-animated")[0]["position"],
            [1.0; 3],
            "parked",
        );
    }

    #[test]
    fn without_a_fragment_the_page_starts_at_the_first_keyframe_with_a_timeline() {
        let view = pick_and_place();
        let html = view.to_html();
        // The timeline is built by the script; its state attributes are there from the start.
        let Some(body) = at(
            "without_a_fragment_the_page_starts_at_the_first_keyframe_with_a_timeline",
            &view,
            "",
        ) else {
            return;
        };
        assert!(html.contains("id=\"panel\""));
        assert_eq!(attribute(&body, "data-t"), Some("0"), "{body}");
        assert_eq!(attribute(&body, "data-keyframe"), Some("0"));
        assert!(
            attribute(&body, "class").is_some_and(|c| c.contains("has-timeline")),
            "{body}"
        );
        assert_eq!(
            attribute(&body, "data-triangles").map(str::to_string),
            Some(view.visible_triangle_count().to_string())
        );
    }

    #[test]
    fn play_runs_the_slider_to_the_end_and_stops() {
        let mut view = View3d::new("play");
        let l = view.layer("motion", true);
        let (v, t) = cube();
        let part = view
            .animated_mesh(l, "part", &v, &t, "#e8762b", 1.0)
            .unwrap();
        let at = |x: f64| Keyframe::new().pose(part, Pose3d::from_translation([x, 0.0, 0.0]));
        view.animation("slide", &[0.0, 1.0], vec![at(0.0), at(1.0)])
            .unwrap();
        // rAF on the virtual clock (headless Chromium does not promise animation frames);
        // press play, then sample the state at 0.5 s and after the end.
        let raf = "<script>window.requestAnimationFrame = function (cb) { \
                   return setTimeout(function () { cb(performance.now()); }, 16); };</script>\n\
                   <script id=\"handey-view3d-data\"";
        let probe = r#"<script>
(function () {
  var b = document.body, start = performance.now();
  document.getElementById("play").click();
  setTimeout(function () {
    b.dataset.midT = b.dataset.t; b.dataset.midWall = String(performance.now() - start);
    b.dataset.midButton = document.getElementById("play").textContent;
  }, 500);
  setTimeout(function () { b.dataset.endButton = document.getElementById("play").textContent; }, 2000);
})();
</script>
</body>"#;
        let html = view
            .to_html()
            .replacen("<script id=\"handey-view3d-data\"", raf, 1)
            .replacen("</body>", probe, 1);
        let chromium = match handey_testkit::require_chromium_or_skip(
            "play_runs_the_slider_to_the_end_and_stops",
        ) {
            Some(c) => c,
            None => return,
        };
        let dir = tempfile::tempdir().unwrap();
        let page = dir.path().join("view.html");
        std::fs::write(&page, html).unwrap();
        let body = handey_testkit::headless_body_tag_with(&chromium, &page, "");
        assert_eq!(attribute(&body, "data-render"), Some("ok"), "{body}");
        // Half-way at 1× speed (the time follows the clock the page sees), still playing.
        let mid: f64 = attribute(&body, "data-mid-t").unwrap().parse().unwrap();
        let wall: f64 = attribute(&body, "data-mid-wall").unwrap().parse().unwrap();
        assert!(mid > 0.0 && mid < 1.0, "{body}");
        assert!(
            (mid - wall / 1000.0).abs() < 0.1,
            "t {mid} after {wall} ms: {body}"
        );
        assert!(
            attribute(&body, "data-mid-button")
                .unwrap()
                .contains("pause"),
            "{body}"
        );
        // At the end: stopped at t = 1, the part at x = 1.
        assert_eq!(attribute(&body, "data-t"), Some("1"), "{body}");
        assert!(
            attribute(&body, "data-end-button")
                .unwrap()
                .contains("play"),
            "{body}"
        );
        let x = floats(&attribute_json(&body, "data-animated")[0]["position"])[0];
        assert!((x - 1.0).abs() < 1e-9, "{body}");
    }
}

/// Names and paths from files (object names, titles, captions) with control
/// characters reach the SVG and HTML outputs as visible escapes: every document parses as XML
/// 1.0 (a strict parser, which refuses C0 controls even as character references), and the
/// markup characters are entities.
mod control_characters {
    use handey_render::{Fill, JointMap, Panel, Sheet, TimePlot, View3d};
    use handey_scanline::{Frame, Region};

    const HOSTILE: &str = "obj\u{1b}]0;pwned\u{7}\u{1b}[2J<b>&\"'\u{0}\u{7f}\u{9b}\u{fffe}";

    /// Parses `xml` to the end, collecting its text and attribute values.
    fn parse(xml: &str) -> String {
        let mut seen = String::new();
        for e in xml::reader::EventReader::from_str(xml) {
            match e.unwrap_or_else(|e| panic!("not well-formed XML: {e}\n{xml}")) {
                xml::reader::XmlEvent::Characters(t) => seen.push_str(&t),
                xml::reader::XmlEvent::StartElement { attributes, .. } => {
                    for a in attributes {
                        seen.push_str(&a.value);
                    }
                }
                _ => {}
            }
        }
        seen
    }

    fn no_raw_controls(text: &str) {
        let bad: Vec<char> = text
            .chars()
            .filter(|c| (c.is_control() && !matches!(c, '\t' | '\n' | '\r')) || *c == '\u{fffe}')
            .collect();
        assert!(bad.is_empty(), "raw {bad:?}");
    }

    /// What every document must show of the hostile name.
    fn escaped_name_in(seen: &str) {
        assert!(
            seen.contains("obj\\u{1b}]0;pwned\\u{7}\\u{1b}[2J<b>&\"'\\u{0}\\u{7f}\\u{9b}\\u{fffe}"),
            "{seen}"
        );
    }

    #[test]
    fn sheets_stay_well_formed() {
        let frame = Frame::new([0.0, 0.0], 0.01, 10, 10).unwrap();
        let mut p = Panel::new(HOSTILE, frame);
        p.region(
            HOSTILE,
            &Region::rect(10, 10, 1, 1, 4, 4),
            Fill::Solid("#a03030"),
        )
        .marker(HOSTILE, [0.02, 0.02], "#000")
        .axes(HOSTILE, HOSTILE);
        let mut sheet = Sheet::new(HOSTILE, 1).with_panel(p);
        sheet.caption(HOSTILE);
        let svg = sheet.to_svg();
        no_raw_controls(&svg);
        escaped_name_in(&parse(&svg));
    }

    #[test]
    fn joint_maps_and_time_plots_stay_well_formed() {
        let mut map = JointMap::new(HOSTILE, [-1.0, 1.0], [-1.0, 1.0], 4, 4).unwrap();
        map.shades(|i, j| (i + j) as f64, HOSTILE);
        map.caption(HOSTILE);
        let svg = map.to_svg();
        no_raw_controls(&svg);
        escaped_name_in(&parse(&svg));

        let mut plot = TimePlot::new(HOSTILE, &[HOSTILE.to_string()]).unwrap();
        plot.piece(
            &[0.0, 1.0],
            &[vec![0.0], vec![1.0]],
            &[vec![0.0], vec![0.0]],
        )
        .unwrap();
        plot.caption(HOSTILE);
        let svg = plot.to_svg();
        no_raw_controls(&svg);
        escaped_name_in(&parse(&svg));
    }

    #[test]
    fn the_3d_page_has_no_raw_controls() {
        let mut view = View3d::new(HOSTILE);
        let layer = view.layer(HOSTILE, true);
        view.mesh(
            layer,
            HOSTILE,
            &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            &[[0, 1, 2]],
            "#808080",
            1.0,
        )
        .unwrap();
        view.note(HOSTILE, HOSTILE);
        let html = view.to_html();
        no_raw_controls(&html);
        // The title and the notes as escaped text; the names in the data as JSON escapes.
        assert!(
            html.contains(
                "<title>obj\\u{1b}]0;pwned\\u{7}\\u{1b}[2J&lt;b&gt;&amp;&quot;&#39;\\u{0}\\u{7f}\\u{9b}\\u{fffe}</title>"
            ),
            "{html}"
        );
        assert!(html.contains("<li>obj\\u{1b}]0;pwned"), "{html}");
        assert!(html.contains("obj\\u001b]0;pwned\\u0007"), "{html}");
    }
}
