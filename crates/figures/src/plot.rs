//! Shared drawing: an SVG canvas into a string, scheme colours, box plots with their points.

use ivf_results::Error;
use plotters::coord::Shift;
use plotters::prelude::*;

/// What a drawing function returns.
pub type Drawn = Result<(), Box<dyn std::error::Error>>;

/// Draw into an SVG document of `w` x `h` pixels.
pub fn svg(
    name: &str,
    (w, h): (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend, Shift>) -> Drawn,
) -> Result<String, Error> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (w, h)).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| Error::input(format!("{name}: {e}")))?;
        draw(&root).map_err(|e| Error::input(format!("{name}: {e}")))?;
        root.present()
            .map_err(|e| Error::input(format!("{name}: {e}")))?;
    }
    Ok(out)
}

/// The legend box every figure uses, at `pos`.
pub fn legend<'a, CT>(
    ch: &mut ChartContext<'a, SVGBackend<'a>, CT>,
    pos: SeriesLabelPosition,
) -> Drawn
where
    CT: plotters::coord::CoordTranslate,
{
    ch.configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// A legend sample: a 20-pixel line in `style`.
pub fn sample(style: impl Into<ShapeStyle>) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    let style = style.into();
    move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style)
}

#[cfg(feature = "png")]
/// Rasterise an SVG document to PNG with resvg; also says whether a font was found for the
/// text (without one the labels are left out).
pub fn rasterize(svg: &str) -> Result<(Vec<u8>, bool), Error> {
    use resvg::{tiny_skia, usvg};
    let mut opt = usvg::Options::default();
    let db = opt.fontdb_mut();
    db.load_system_fonts();
    // The figures ask for "sans-serif"; fontdb maps it to Arial unless told otherwise, so map it
    // to the first sans family installed (DejaVu Sans on Debian).
    let sans = db
        .faces()
        .flat_map(|f| f.families.iter().map(|(name, _)| name.clone()))
        .find(|n| n.contains("Sans") && !n.contains("Mono"))
        .or_else(|| {
            db.faces()
                .next()
                .and_then(|f| f.families.first().map(|x| x.0.clone()))
        });
    if let Some(s) = &sans {
        db.set_sans_serif_family(s.clone());
    }
    let fonts = sans.is_some();
    let tree = usvg::Tree::from_str(svg, &opt)
        .map_err(|e| Error::input(format!("cannot read the figure's SVG: {e}")))?;
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| Error::input(format!("figure of size {size:?} cannot be rasterised")))?;
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    let png = pixmap
        .encode_png()
        .map_err(|e| Error::input(format!("cannot encode PNG: {e}")))?;
    Ok((png, fonts))
}

/// Without the `png` feature there is no rasteriser: the error says how to get one.
#[cfg(not(feature = "png"))]
pub fn rasterize(_svg: &str) -> Result<(Vec<u8>, bool), Error> {
    Err(Error::input(
        "--format png: this build has no PNG rasteriser (rebuild with -p ivf-cli --features png, or use --format svg)",
    ))
}

/// One colour per scheme (and a grey for anything else), fixed so figures agree.
pub fn scheme_color(scheme: &str) -> RGBColor {
    match scheme {
        "ivf" => RGBColor(31, 119, 180),
        "svf" => RGBColor(255, 127, 14),
        "vf" => RGBColor(44, 160, 44),
        "adm" => RGBColor(214, 39, 40),
        "ivf-nobeta" => RGBColor(148, 103, 189),
        "ivf-nobeta-wait" => RGBColor(140, 86, 75),
        _ => RGBColor(110, 110, 110),
    }
}

/// A palette for series without a scheme (solvers, back-ends): the 20 colours of matplotlib's
/// tab20, dark shades first, so up to 10 series differ strongly and 20 differ at all.
pub fn palette(i: usize) -> RGBColor {
    const P: [RGBColor; 20] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
        RGBColor(174, 199, 232),
        RGBColor(255, 187, 120),
        RGBColor(152, 223, 138),
        RGBColor(255, 152, 150),
        RGBColor(197, 176, 213),
        RGBColor(196, 156, 148),
        RGBColor(247, 182, 210),
        RGBColor(199, 199, 199),
        RGBColor(219, 219, 141),
        RGBColor(158, 218, 229),
    ];
    P[i % P.len()]
}

/// Display name of a scheme.
pub fn scheme_label(scheme: &str) -> String {
    match scheme {
        "ivf" => "I-VF".into(),
        "svf" => "S-VF".into(),
        "vf" => "VF".into(),
        "adm" => "Adm".into(),
        "ivf-nobeta" => "I-VF, no beta".into(),
        "ivf-nobeta-wait" => "I-VF, no beta, I-VF's wait".into(),
        other => other.into(),
    }
}

/// Quartiles by linear interpolation (as numpy's default), and Tukey's whisker ends.
pub fn five_numbers(values: &[f64]) -> Option<[f64; 5]> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let h = p * (v.len() - 1) as f64;
        let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
        v[lo] + (h - lo as f64) * (v[hi] - v[lo])
    };
    let (q1, med, q3) = (q(0.25), q(0.5), q(0.75));
    let iqr = q3 - q1;
    let lo = v
        .iter()
        .copied()
        .find(|x| *x >= q1 - 1.5 * iqr)
        .unwrap_or(q1);
    let hi = v
        .iter()
        .rev()
        .copied()
        .find(|x| *x <= q3 + 1.5 * iqr)
        .unwrap_or(q3);
    Some([lo, q1, med, q3, hi])
}

/// Value range of `values` with a margin, for an axis.
pub fn padded_range(values: impl IntoIterator<Item = f64>) -> std::ops::Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.08).max(hi.abs().max(1e-9) * 1e-3);
    (lo - pad)..(hi + pad)
}

/// A box at x position `x` (width `w`) with median line and whiskers.
pub fn box_elements(x: f64, w: f64, s: [f64; 5], color: RGBColor) -> Vec<PathElement<(f64, f64)>> {
    let [lo, q1, med, q3, hi] = s;
    let style = ShapeStyle::from(&color).stroke_width(2);
    vec![
        PathElement::new(
            vec![
                (x - w, q1),
                (x + w, q1),
                (x + w, q3),
                (x - w, q3),
                (x - w, q1),
            ],
            style,
        ),
        PathElement::new(vec![(x - w, med), (x + w, med)], style.stroke_width(3)),
        PathElement::new(vec![(x, q3), (x, hi)], style),
        PathElement::new(vec![(x, q1), (x, lo)], style),
        PathElement::new(vec![(x - w / 2.0, hi), (x + w / 2.0, hi)], style),
        PathElement::new(vec![(x - w / 2.0, lo), (x + w / 2.0, lo)], style),
    ]
}

/// A deterministic horizontal jitter in [-1, 1] for point `k` (no randomness in figures).
pub fn jitter(k: usize) -> f64 {
    // The golden-ratio sequence spreads points evenly.
    let f = (k as f64 * 0.618_033_988_75).fract();
    2.0 * f - 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn five_numbers_match_numpy_percentiles() {
        // numpy.percentile([1, 2, 3, 4, 100], [25, 50, 75]) = 2, 3, 4; Tukey: 100 is an outlier.
        let s = five_numbers(&[4.0, 1.0, 100.0, 3.0, 2.0, f64::NAN]).unwrap();
        assert_eq!(s, [1.0, 2.0, 3.0, 4.0, 4.0]);
        assert!(five_numbers(&[f64::NAN]).is_none());
    }
}
