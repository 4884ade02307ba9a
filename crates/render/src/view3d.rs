//! A self-contained 3-D HTML page (inline JavaScript on a 2-D canvas) of world-frame geometry.
//!
//! [`View3d`] collects neutral geometry — triangle meshes, polylines and labelled markers, each in
//! a named [`LayerId`] layer — in the world frame (metres, z up) and writes one HTML page with no
//! external resources: the geometry is embedded as JSON (coordinates rounded to 0.1 mm) in a
//! `<script type="application/json" id="handey-view3d-data">` element and drawn by a small inline
//! script on a 2-D canvas. The page needs no WebGL or GPU, so it also renders in headless
//! browsers.
//!
//! Drawing: perspective projection and flat Lambert shading from the face normal (light from
//! the camera, a little above). Opaque meshes are taken as closed solids (back faces culled) and
//! filled through a software depth buffer, supersampled 2 × 2 when the window is small enough,
//! so touching solids (a part on a table) occlude each other correctly; see-through meshes are
//! then blended farthest first (painter's algorithm), shaded on both sides. Polylines, markers,
//! labels and the axes gizmo are drawn on top.
//!
//! After its first frame the script sets, on `<body>`, `data-render="ok"`,
//! `data-triangles="<n>"` (the triangles of visible layers in front of the camera, culled back
//! faces included) and `data-filled="<n>"` (the triangles that coloured at least one pixel); an
//! uncaught script error sets `data-render="error: <message>"` instead.

use crate::error::RenderError;
use crate::text::check_colour;
use crate::text::trimmed_4 as number;
use std::fmt::Write as _;

/// A layer of a [`View3d`], returned by [`View3d::layer`]; only valid on the view that made it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LayerId(usize);

#[derive(Debug, Clone, PartialEq)]
struct Layer {
    name: String,
    visible: bool,
}

#[derive(Debug, Clone, PartialEq)]
struct Mesh {
    layer: usize,
    name: String,
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    colour: String,
    opacity: f64,
}

#[derive(Debug, Clone, PartialEq)]
struct Polyline3d {
    layer: usize,
    name: String,
    points: Vec<[f64; 3]>,
    colour: String,
}

#[derive(Debug, Clone, PartialEq)]
struct Marker {
    layer: usize,
    label: String,
    point: [f64; 3],
    colour: String,
}

/// A 3-D scene of meshes, polylines and markers in named layers, written as one HTML page.
///
/// Coordinates are world-frame metres with z up. Items are drawn per layer; each layer gets a
/// checkbox (initially `visible`) and a legend entry. [`View3d::to_html`] is deterministic.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct View3d {
    title: String,
    layers: Vec<Layer>,
    meshes: Vec<Mesh>,
    polylines: Vec<Polyline3d>,
    markers: Vec<Marker>,
}

impl View3d {
    /// An empty view with a page title.
    pub fn new(title: &str) -> View3d {
        View3d {
            title: title.to_string(),
            ..View3d::default()
        }
    }

    /// Adds a named layer (e.g. "scene", "robot at start", "robot at grasp (pickup)");
    /// `visible` is its initial checkbox state.
    pub fn layer(&mut self, name: &str, visible: bool) -> LayerId {
        self.layers.push(Layer {
            name: name.to_string(),
            visible,
        });
        LayerId(self.layers.len() - 1) // just pushed: len >= 1
    }

    /// Adds a triangle mesh: `vertices` in the world frame, `triangles` as 0-based vertex indices
    /// ordered counter-clockwise seen from outside, flat-shaded in `colour` (CSS hex, `"#rgb"` or
    /// `"#rrggbb"`) with `opacity` in `0..=1`. An opaque mesh (`opacity == 1`) should be a
    /// closed solid: its back faces are not drawn.
    pub fn mesh(
        &mut self,
        layer: LayerId,
        name: &str,
        vertices: &[[f64; 3]],
        triangles: &[[u32; 3]],
        colour: &str,
        opacity: f64,
    ) -> Result<(), RenderError> {
        const KIND: &str = "mesh";
        self.check_layer(KIND, name, layer)?;
        let colour = check_colour(KIND, name, colour)?;
        check_points(KIND, name, vertices)?;
        for (t, tri) in triangles.iter().enumerate() {
            for &v in tri {
                if usize::try_from(v).map_or(true, |v| v >= vertices.len()) {
                    return Err(RenderError::TriangleIndexOutOfRange {
                        mesh: name.to_string(),
                        triangle: t,
                        vertex: v,
                        vertex_count: vertices.len(),
                    });
                }
            }
        }
        if !(0.0..=1.0).contains(&opacity) {
            return Err(RenderError::BadOpacity {
                mesh: name.to_string(),
                opacity,
            });
        }
        self.meshes.push(Mesh {
            layer: layer.0,
            name: name.to_string(),
            vertices: vertices.to_vec(),
            triangles: triangles.to_vec(),
            colour,
            opacity,
        });
        Ok(())
    }

    /// Adds a polyline through `points` (e.g. the gripper reference point's path), drawn on top
    /// of the meshes with a dot at every point; a non-empty `name` is written beside its last
    /// point.
    pub fn polyline(
        &mut self,
        layer: LayerId,
        name: &str,
        points: &[[f64; 3]],
        colour: &str,
    ) -> Result<(), RenderError> {
        const KIND: &str = "polyline";
        self.check_layer(KIND, name, layer)?;
        let colour = check_colour(KIND, name, colour)?;
        if points.is_empty() {
            return Err(RenderError::EmptyPolyline {
                name: name.to_string(),
            });
        }
        check_points(KIND, name, points)?;
        self.polylines.push(Polyline3d {
            layer: layer.0,
            name: name.to_string(),
            points: points.to_vec(),
            colour,
        });
        Ok(())
    }

    /// Adds a labelled point marker at `p` (world frame), drawn on top of everything.
    pub fn marker(
        &mut self,
        layer: LayerId,
        label: &str,
        p: [f64; 3],
        colour: &str,
    ) -> Result<(), RenderError> {
        const KIND: &str = "marker";
        self.check_layer(KIND, label, layer)?;
        let colour = check_colour(KIND, label, colour)?;
        check_points(KIND, label, &[p])?;
        self.markers.push(Marker {
            layer: layer.0,
            label: label.to_string(),
            point: p,
            colour,
        });
        Ok(())
    }

    /// The number of triangles in initially visible layers: the page's first-frame
    /// `data-triangles` when the whole scene is in front of the camera (it always is for the
    /// initial view, which looks at the visible geometry from outside its bounding sphere).
    pub fn visible_triangle_count(&self) -> usize {
        self.meshes
            .iter()
            .filter(|m| self.layers.get(m.layer).is_some_and(|l| l.visible))
            .map(|m| m.triangles.len())
            .sum()
    }

    /// The self-contained HTML page (deterministic: the same input gives the same bytes).
    pub fn to_html(&self) -> String {
        let title = escape_html(&self.title);
        let mut html = String::with_capacity(16 * 1024);
        html.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
        html.push_str("<meta name=\"generator\" content=\"handey-render view3d\">\n");
        let _ = writeln!(html, "<title>{title}</title>");
        let _ = writeln!(html, "<style>{STYLE}</style>");
        html.push_str("</head>\n<body>\n<canvas id=\"view\"></canvas>\n<div id=\"panel\">\n");
        let _ = writeln!(html, "<h1>{title}</h1>");
        html.push_str(
            "<div id=\"legend\"></div>\n<button id=\"reset\" type=\"button\">reset view</button>\n\
             <p class=\"hint\">drag: orbit &middot; shift-drag or right-drag: pan &middot; \
             wheel: zoom</p>\n</div>\n",
        );
        html.push_str("<script id=\"handey-view3d-data\" type=\"application/json\">");
        self.write_json(&mut html);
        html.push_str("</script>\n");
        let _ = writeln!(html, "<script>{SCRIPT}</script>");
        html.push_str("</body>\n</html>\n");
        html
    }

    fn check_layer(
        &self,
        kind: &'static str,
        name: &str,
        layer: LayerId,
    ) -> Result<(), RenderError> {
        if layer.0 < self.layers.len() {
            Ok(())
        } else {
            Err(RenderError::UnknownLayer {
                kind,
                name: name.to_string(),
                layer: layer.0,
                layer_count: self.layers.len(),
            })
        }
    }

    fn write_json(&self, out: &mut String) {
        out.push_str("{\"title\":");
        json_string(out, &self.title);
        out.push_str(",\n\"layers\":[");
        for (i, l) in self.layers.iter().enumerate() {
            comma(out, i);
            out.push_str("{\"name\":");
            json_string(out, &l.name);
            let _ = write!(out, ",\"visible\":{}}}", l.visible);
        }
        out.push_str("],\n\"meshes\":[");
        for (i, m) in self.meshes.iter().enumerate() {
            comma(out, i);
            let _ = write!(out, "\n{{\"layer\":{},\"name\":", m.layer);
            json_string(out, &m.name);
            let _ = write!(
                out,
                ",\"colour\":\"{}\",\"opacity\":{},\"vertices\":",
                m.colour,
                number(m.opacity)
            );
            json_points(out, &m.vertices);
            out.push_str(",\"triangles\":[");
            for (k, v) in m.triangles.iter().flatten().enumerate() {
                comma(out, k);
                let _ = write!(out, "{v}");
            }
            out.push_str("]}");
        }
        out.push_str("],\n\"polylines\":[");
        for (i, p) in self.polylines.iter().enumerate() {
            comma(out, i);
            let _ = write!(out, "\n{{\"layer\":{},\"name\":", p.layer);
            json_string(out, &p.name);
            let _ = write!(out, ",\"colour\":\"{}\",\"points\":", p.colour);
            json_points(out, &p.points);
            out.push('}');
        }
        out.push_str("],\n\"markers\":[");
        for (i, m) in self.markers.iter().enumerate() {
            comma(out, i);
            let _ = write!(out, "\n{{\"layer\":{},\"label\":", m.layer);
            json_string(out, &m.label);
            let _ = write!(out, ",\"colour\":\"{}\",\"point\":", m.colour);
            json_points(out, &[m.point]);
            out.push('}');
        }
        out.push_str("]}");
    }
}

fn comma(out: &mut String, i: usize) {
    if i > 0 {
        out.push(',');
    }
}

/// Every coordinate finite, or an error naming the first bad one.
fn check_points(kind: &'static str, name: &str, points: &[[f64; 3]]) -> Result<(), RenderError> {
    for (index, p) in points.iter().enumerate() {
        for (axis, &value) in ['x', 'y', 'z'].into_iter().zip(p) {
            if !value.is_finite() {
                return Err(RenderError::NonFiniteCoordinate {
                    kind,
                    name: name.to_string(),
                    index,
                    axis,
                    value,
                });
            }
        }
    }
    Ok(())
}

/// Points as one flat JSON array `[x0,y0,z0,x1,...]`.
fn json_points(out: &mut String, points: &[[f64; 3]]) {
    out.push('[');
    for (k, v) in points.iter().flatten().enumerate() {
        comma(out, k);
        out.push_str(&number(*v));
    }
    out.push(']');
}

/// A JSON string literal that is also safe inside an HTML `<script>` element.
fn json_string(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            '<' | '>' | '&' | '\u{2028}' | '\u{2029}' => {
                let _ = write!(out, "\\u{:04x}", u32::from(c));
            }
            c if u32::from(c) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", u32::from(c));
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

fn escape_html(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

const STYLE: &str = r##"
html, body { margin: 0; height: 100%; overflow: hidden; background: #f4f4f2;
  font: 13px/1.35 system-ui, sans-serif; color: #222; }
#view { position: absolute; left: 0; top: 0; width: 100%; height: 100%; cursor: grab; }
#panel { position: absolute; left: 10px; top: 10px; max-height: calc(100% - 40px); overflow: auto;
  max-width: 330px; background: rgba(255,255,255,0.88); border: 1px solid #ccc;
  border-radius: 6px; padding: 8px 12px; }
#panel h1 { font-size: 15px; margin: 0 0 6px 0; }
.layer { margin: 4px 0; }
.layer > label { font-weight: 600; cursor: pointer; }
.item { margin-left: 22px; display: flex; align-items: center; gap: 6px; }
.swatch { display: inline-block; width: 12px; height: 12px; border: 1px solid #0005;
  flex: none; }
.swatch.line { height: 3px; border: none; }
.hint { color: #666; margin: 6px 0 0 0; font-size: 11px; }
button { margin-top: 6px; }
"##;

const SCRIPT: &str = r##"
(function () {
  "use strict";
  var body = document.body;
  window.onerror = function (msg) { body.dataset.render = "error: " + msg; };
  var data = JSON.parse(document.getElementById("handey-view3d-data").textContent);
  var canvas = document.getElementById("view");
  var ctx = canvas.getContext("2d");
  var FOV = 45 * Math.PI / 180, AZ0 = 40 * Math.PI / 180, EL0 = 28 * Math.PI / 180;
  var visible = data.layers.map(function (l) { return l.visible; });
  var cam = null, W = 0, H = 0, pending = false;

  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function add(a, b) { return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]; }
  function scale(a, s) { return [a[0] * s, a[1] * s, a[2] * s]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) {
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  }
  function length(a) { return Math.sqrt(dot(a, a)); }
  function unit(a) { var n = length(a); return n > 0 ? scale(a, 1 / n) : [0, 0, 0]; }
  function triples(flat) {
    var out = [];
    for (var i = 0; i + 2 < flat.length; i += 3) out.push([flat[i], flat[i + 1], flat[i + 2]]);
    return out;
  }
  function append(dst, src) { for (var i = 0; i < src.length; i++) dst.push(src[i]); }
  function rgb(hex) {
    return [1, 3, 5].map(function (i) { return parseInt(hex.substr(i, 2), 16); });
  }

  // Geometry, with world-frame face normals (CCW seen from outside).
  var meshes = data.meshes.map(function (m) {
    var v = triples(m.vertices), t = triples(m.triangles);
    var n = t.map(function (f) { return unit(cross(sub(v[f[1]], v[f[0]]), sub(v[f[2]], v[f[0]]))); });
    return { layer: m.layer, v: v, t: t, n: n, rgb: rgb(m.colour), opacity: m.opacity,
             opaque: m.opacity >= 1 };
  });
  var polylines = data.polylines.map(function (p) {
    return { layer: p.layer, name: p.name, colour: p.colour, pts: triples(p.points) };
  });
  var markers = data.markers.map(function (m) {
    return { layer: m.layer, label: m.label, colour: m.colour, p: triples(m.point)[0] };
  });

  function box(points) {
    var lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    points.forEach(function (p) {
      for (var k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], p[k]); hi[k] = Math.max(hi[k], p[k]); }
    });
    if (!(lo[0] <= hi[0])) { lo = [-0.5, -0.5, -0.5]; hi = [0.5, 0.5, 0.5]; }
    return [lo, hi];
  }

  // Initial camera: at the visible geometry's bounding-box centre, from a 3/4 view above.
  function resetView() {
    var pts = [];
    meshes.forEach(function (m) { if (visible[m.layer]) append(pts, m.v); });
    polylines.forEach(function (p) { if (visible[p.layer]) append(pts, p.pts); });
    markers.forEach(function (m) { if (visible[m.layer]) pts.push(m.p); });
    var b = box(pts), r = Math.max(0.5 * length(sub(b[1], b[0])), 1e-3);
    cam = { target: scale(add(b[0], b[1]), 0.5), dist: 1.15 * r / Math.sin(FOV / 2),
            az: AZ0, el: EL0 };
  }

  function basis() {
    var ce = Math.cos(cam.el);
    var e = [ce * Math.cos(cam.az), ce * Math.sin(cam.az), Math.sin(cam.el)];
    var f = scale(e, -1), r = unit(cross(f, [0, 0, 1])), u = cross(r, f);
    return { eye: add(cam.target, scale(e, cam.dist)), f: f, r: r, u: u,
             focal: (H / 2) / Math.tan(FOV / 2), near: cam.dist * 1e-3,
             light: unit(add(add(e, scale(u, 0.7)), scale(r, -0.3))) };
  }

  function project(B, p) {
    var d = sub(p, B.eye), z = dot(d, B.f);
    return [W / 2 + dot(d, B.r) * B.focal / z, H / 2 - dot(d, B.u) * B.focal / z, z];
  }

  function haloText(text, x, y, colour) {
    ctx.lineWidth = 3; ctx.strokeStyle = "rgba(255,255,255,0.9)"; ctx.strokeText(text, x, y);
    ctx.fillStyle = colour; ctx.fillText(text, x, y);
  }

  function drawGizmo(B) {
    var ox = 48, oy = H - 48, len = 32;
    var axes = [[[1, 0, 0], "#d02020", "x"], [[0, 1, 0], "#20a020", "y"], [[0, 0, 1], "#2040d0", "z"]];
    axes.sort(function (a, b) { return dot(b[0], B.f) - dot(a[0], B.f); });
    ctx.font = "bold 12px sans-serif"; ctx.textAlign = "center"; ctx.textBaseline = "middle";
    axes.forEach(function (a) {
      var x = ox + len * dot(a[0], B.r), y = oy - len * dot(a[0], B.u);
      ctx.strokeStyle = a[1]; ctx.lineWidth = 3;
      ctx.beginPath(); ctx.moveTo(ox, oy); ctx.lineTo(x, y); ctx.stroke();
      haloText(a[2], ox + 1.3 * (x - ox), oy + 1.3 * (y - oy), a[1]);
    });
    ctx.textAlign = "left"; ctx.textBaseline = "alphabetic";
  }

  // Software depth buffer, supersampled SS x SS and scaled down onto the visible canvas.
  var BG = [244, 244, 242], off = document.createElement("canvas"), offCtx = off.getContext("2d");
  var img = null, pixels = null, zbuf = null;

  // Fills a triangle (buffer pixels, z = camera depth) where it is nearer than the depth
  // buffer (1/z, interpolated linearly in screen space): an opaque one writes colour and
  // depth, a see-through one blends with `alpha` and leaves the depth. Returns pixels touched.
  function raster(a, b, c, col, alpha, Wp, Hp) {
    var bx = b[0] - a[0], by = b[1] - a[1], cx = c[0] - a[0], cy = c[1] - a[1];
    var area = bx * cy - by * cx;
    if (!(Math.abs(area) > 1e-9)) return 0;
    var x0 = Math.max(0, Math.floor(Math.min(a[0], b[0], c[0])));
    var x1 = Math.min(Wp - 1, Math.ceil(Math.max(a[0], b[0], c[0])));
    var y0 = Math.max(0, Math.floor(Math.min(a[1], b[1], c[1])));
    var y1 = Math.min(Hp - 1, Math.ceil(Math.max(a[1], b[1], c[1])));
    var inv = 1 / area, ia = 1 / a[2], db = 1 / b[2] - ia, dc = 1 / c[2] - ia, touched = 0;
    var packed = ((255 << 24) | (col[2] << 16) | (col[1] << 8) | col[0]) >>> 0;
    for (var y = y0; y <= y1; y++) {
      var qy = y + 0.5 - a[1], qx = x0 + 0.5 - a[0];
      var wb = (qx * cy - qy * cx) * inv, wc = (bx * qy - by * qx) * inv;
      for (var x = x0; x <= x1; x++, wb += cy * inv, wc -= by * inv) {
        if (wb < 0 || wc < 0 || wb + wc > 1) continue;
        var iz = ia + wb * db + wc * dc, i = y * Wp + x;
        if (iz <= zbuf[i]) continue;
        touched++;
        if (alpha >= 1) { zbuf[i] = iz; pixels[i] = packed; continue; }
        var d = img.data, k = 4 * i;
        d[k] += alpha * (col[0] - d[k]); d[k + 1] += alpha * (col[1] - d[k + 1]);
        d[k + 2] += alpha * (col[2] - d[k + 2]);
      }
    }
    return touched;
  }

  function draw() {
    var dpr = window.devicePixelRatio || 1;
    W = canvas.clientWidth || window.innerWidth || 800;
    H = canvas.clientHeight || window.innerHeight || 600;
    if (canvas.width !== Math.round(W * dpr) || canvas.height !== Math.round(H * dpr)) {
      canvas.width = Math.round(W * dpr); canvas.height = Math.round(H * dpr);
    }
    var ss = W * H * dpr * dpr <= 2.5e6 ? 2 : 1, k = dpr * ss;
    var Wp = Math.max(1, Math.round(W * k)), Hp = Math.max(1, Math.round(H * k));
    if (!img || img.width !== Wp || img.height !== Hp) {
      off.width = Wp; off.height = Hp;
      img = offCtx.createImageData(Wp, Hp);
      pixels = new Uint32Array(img.data.buffer); zbuf = new Float32Array(Wp * Hp);
    }
    pixels.fill(((255 << 24) | (BG[2] << 16) | (BG[1] << 8) | BG[0]) >>> 0);
    zbuf.fill(0);
    var B = basis(), opaque = [], seeThrough = [], taken = 0, filled = 0;
    meshes.forEach(function (m) {
      if (!visible[m.layer]) return;
      var P = m.v.map(function (p) { var q = project(B, p); return [q[0] * k, q[1] * k, q[2]]; });
      m.t.forEach(function (f, i) {
        var a = P[f[0]], b = P[f[1]], c = P[f[2]];
        if (a[2] < B.near || b[2] < B.near || c[2] < B.near) return;  // behind the camera
        taken++;
        var n = m.n[i];
        if (dot(n, sub(B.eye, m.v[f[0]])) < 0) {
          if (m.opaque) return;  // a back face of a closed solid is hidden by its front faces
          n = scale(n, -1);  // see-through: shade both sides
        }
        var s = 0.32 + 0.68 * Math.max(0, dot(n, B.light));
        var face = { a: a, b: b, c: c, depth: a[2] + b[2] + c[2], alpha: m.opacity,
                     col: m.rgb.map(function (x) { return Math.round(x * s); }) };
        (m.opaque ? opaque : seeThrough).push(face);
      });
    });
    // Opaque faces in any order (depth buffer), then see-through ones farthest first (painter's).
    seeThrough.sort(function (x, y) { return y.depth - x.depth; });
    opaque.concat(seeThrough).forEach(function (t) {
      if (raster(t.a, t.b, t.c, t.col, t.alpha, Wp, Hp) > 0) filled++;
    });
    offCtx.putImageData(img, 0, 0);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.globalAlpha = 1; ctx.imageSmoothingEnabled = true; ctx.imageSmoothingQuality = "high";
    ctx.drawImage(off, 0, 0, W, H);
    ctx.globalAlpha = 1;
    ctx.font = "12px sans-serif";
    polylines.forEach(function (pl) {
      if (!visible[pl.layer]) return;
      var P = pl.pts.map(function (p) { return project(B, p); });
      ctx.strokeStyle = pl.colour; ctx.fillStyle = pl.colour; ctx.lineWidth = 2.5;
      ctx.beginPath();
      for (var i = 1; i < P.length; i++) {
        if (P[i - 1][2] < B.near || P[i][2] < B.near) continue;
        ctx.moveTo(P[i - 1][0], P[i - 1][1]); ctx.lineTo(P[i][0], P[i][1]);
      }
      ctx.stroke();
      P.forEach(function (q) {
        if (q[2] < B.near) return;
        ctx.beginPath(); ctx.arc(q[0], q[1], 2.5, 0, 2 * Math.PI); ctx.fill();
      });
      var last = P[P.length - 1];
      if (pl.name && last && last[2] >= B.near) haloText(pl.name, last[0] + 7, last[1] - 7, pl.colour);
    });
    markers.forEach(function (m) {
      if (!visible[m.layer]) return;
      var q = project(B, m.p);
      if (q[2] < B.near) return;
      ctx.beginPath(); ctx.arc(q[0], q[1], 5, 0, 2 * Math.PI);
      ctx.fillStyle = "#ffffff"; ctx.fill();
      ctx.strokeStyle = m.colour; ctx.lineWidth = 2.5; ctx.stroke();
      if (m.label) haloText(m.label, q[0] + 8, q[1] - 8, m.colour);
    });
    drawGizmo(B);
    return { triangles: taken, filled: filled };
  }

  function frame() {
    var n = draw();
    body.dataset.triangles = String(n.triangles);
    body.dataset.filled = String(n.filled);
    if (!String(body.dataset.render || "").startsWith("error")) body.dataset.render = "ok";
  }
  function redraw() {
    if (pending) return;
    pending = true;
    window.requestAnimationFrame(function () { pending = false; frame(); });
  }

  // Legend: a checkbox per layer, then the distinct (name, colour) items in it.
  var legend = document.getElementById("legend");
  data.layers.forEach(function (layer, i) {
    var div = document.createElement("div"); div.className = "layer";
    var label = document.createElement("label"), check = document.createElement("input");
    check.type = "checkbox"; check.checked = visible[i];
    check.addEventListener("change", function () { visible[i] = check.checked; redraw(); });
    label.appendChild(check); label.appendChild(document.createTextNode(" " + layer.name));
    div.appendChild(label);
    var seen = {};
    function item(name, colour, line) {
      var key = name + "\u0000" + colour;
      if (seen[key]) return;
      seen[key] = true;
      var row = document.createElement("div"), sw = document.createElement("span");
      row.className = "item"; sw.className = line ? "swatch line" : "swatch";
      sw.style.background = colour;
      row.appendChild(sw); row.appendChild(document.createTextNode(name));
      div.appendChild(row);
    }
    data.meshes.forEach(function (m) { if (m.layer === i) item(m.name, m.colour, false); });
    data.polylines.forEach(function (p) { if (p.layer === i) item(p.name, p.colour, true); });
    data.markers.forEach(function (m) { if (m.layer === i) item(m.label, m.colour, false); });
    legend.appendChild(div);
  });
  document.getElementById("reset").addEventListener("click", function () { resetView(); redraw(); });

  // Orbit (drag), pan (shift-drag or right-drag), zoom (wheel).
  var drag = null;
  canvas.addEventListener("contextmenu", function (e) { e.preventDefault(); });
  canvas.addEventListener("mousedown", function (e) {
    drag = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey };
    e.preventDefault();
  });
  window.addEventListener("mouseup", function () { drag = null; });
  window.addEventListener("mousemove", function (e) {
    if (!drag) return;
    var dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.pan) {
      var B = basis(), m = cam.dist * Math.tan(FOV / 2) / (H / 2);
      cam.target = add(cam.target, add(scale(B.r, -dx * m), scale(B.u, dy * m)));
    } else {
      cam.az -= dx * 0.01;
      cam.el = Math.max(-1.55, Math.min(1.55, cam.el + dy * 0.01));
    }
    redraw();
  });
  canvas.addEventListener("wheel", function (e) {
    e.preventDefault();
    cam.dist = Math.max(1e-4, cam.dist * Math.exp(0.0015 * e.deltaY));
    redraw();
  }, { passive: false });
  window.addEventListener("resize", redraw);

  resetView();
  frame();
})();
"##;

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_to_a_tenth_of_a_millimetre_without_negative_zero() {
        assert_eq!(number(0.12345678), "0.1235");
        assert_eq!(number(1.0), "1");
        assert_eq!(number(-0.00001), "0");
        assert_eq!(number(-2.5), "-2.5");
    }

    #[test]
    fn colours_are_normalised_or_rejected() {
        assert_eq!(check_colour("mesh", "m", "#AbC").unwrap(), "#aabbcc");
        assert_eq!(check_colour("mesh", "m", "#b03030").unwrap(), "#b03030");
        for bad in ["b03030", "#b0303", "#ggg", "red", "#", "#b03030ff", "#ｂ03"] {
            assert!(check_colour("mesh", "m", bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn strings_cannot_close_the_script_element() {
        let mut s = String::new();
        json_string(&mut s, "a</script>\"\\\n\u{1}");
        assert_eq!(s, r#""a\u003c/script\u003e\"\\\n\u0001""#);
    }
}
