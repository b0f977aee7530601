//! `model.png`: the FMU's icon (FMI 2.0 section 2.2.1), rasterised from the vector shapes of
//! `pages::icon` with tiny-skia, so the build needs no Python or system library.

use pages::icon::{icon_shapes, Rgba, Shape};
use tiny_skia::{
    Color, FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Stroke, Transform,
};

/// Side of the square icon, px.
pub const ICON_PX: u32 = 256;

fn paint(c: Rgba) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(Color::from_rgba8(c[0], c[1], c[2], c[3]));
    p.anti_alias = true;
    p
}

fn path(points: &[(f64, f64)], close: bool) -> Option<tiny_skia::Path> {
    let s = ICON_PX as f32;
    let mut b = PathBuilder::new();
    let (first, rest) = points.split_first()?;
    b.move_to(first.0 as f32 * s, first.1 as f32 * s);
    for p in rest {
        b.line_to(p.0 as f32 * s, p.1 as f32 * s);
    }
    if close {
        b.close();
    }
    b.finish()
}

/// The PNG bytes of the icon of `model_identifier`, or None when it has no icon.
pub fn model_png(model_identifier: &str) -> Result<Option<Vec<u8>>, String> {
    let shapes = icon_shapes(model_identifier);
    if shapes.is_empty() {
        return Ok(None);
    }
    let mut pixmap = Pixmap::new(ICON_PX, ICON_PX).ok_or("icon: cannot allocate the pixmap")?;
    pixmap.fill(Color::WHITE);
    let scale = ICON_PX as f32;
    for shape in &shapes {
        match shape {
            Shape::Polygon {
                points,
                fill,
                outline,
            } => {
                let Some(p) = path(points, true) else {
                    continue;
                };
                pixmap.fill_path(
                    &p,
                    &paint(*fill),
                    FillRule::Winding,
                    Transform::identity(),
                    None,
                );
                if let Some((colour, width)) = outline {
                    let stroke = Stroke {
                        width: *width as f32 * scale,
                        line_join: LineJoin::Round,
                        ..Stroke::default()
                    };
                    pixmap.stroke_path(&p, &paint(*colour), &stroke, Transform::identity(), None);
                }
            }
            Shape::Line {
                points,
                colour,
                width,
            } => {
                let Some(p) = path(points, false) else {
                    continue;
                };
                let stroke = Stroke {
                    width: *width as f32 * scale,
                    line_cap: LineCap::Round,
                    line_join: LineJoin::Round,
                    ..Stroke::default()
                };
                pixmap.stroke_path(&p, &paint(*colour), &stroke, Transform::identity(), None);
            }
        }
    }
    pixmap
        .encode_png()
        .map(Some)
        .map_err(|e| format!("icon of {model_identifier}: {e}"))
}
