//! Labels with real subscripts and superscripts: $D_y$, $\hat d_y$,
//! $\Delta_y$, $k_n$ drawn as in the paper, not as "D_y".
//!
//! A label is plain text with a small markup: `_x` or `_{xy}` is a
//! subscript, `^x` or `^{xy}` a superscript. [`draw_label`] draws it in
//! pieces (the embedded DejaVu Sans at 0.7 of the size, lowered or raised),
//! horizontally or reading upwards (a y-axis title); [`plain`] gives the
//! Unicode form where plotters draws the text itself (legends), with
//! Unicode subscript letters where they exist (`k_n` -> `kₙ`) and the
//! markup dropped where they do not (`D_y` -> `Dy`).

use super::DrawError;

type Result<T, E = DrawError> = std::result::Result<T, E>;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontTransform;

/// One run of a label: its text and its level (0 normal, -1 subscript,
/// +1 superscript).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Piece {
    /// The text.
    pub text: String,
    /// -1 subscript, 0 normal, +1 superscript.
    pub level: i8,
}

/// Split a label into its runs (see the module docs for the markup).
pub fn pieces(label: &str) -> Vec<Piece> {
    let mut out: Vec<Piece> = Vec::new();
    let mut push = |text: String, level: i8| {
        if text.is_empty() {
            return;
        }
        match out.last_mut() {
            Some(p) if p.level == level => p.text.push_str(&text),
            _ => out.push(Piece { text, level }),
        }
    };
    let mut chars = label.chars().peekable();
    let mut normal = String::new();
    while let Some(c) = chars.next() {
        let level = match c {
            '_' => -1,
            '^' => 1,
            _ => {
                normal.push(c);
                continue;
            }
        };
        let Some(&next) = chars.peek() else {
            normal.push(c);
            break;
        };
        if next.is_whitespace() {
            normal.push(c);
            continue;
        }
        push(std::mem::take(&mut normal), 0);
        chars.next();
        let mut script = String::new();
        if next == '{' {
            for d in chars.by_ref() {
                if d == '}' {
                    break;
                }
                script.push(d);
            }
        } else {
            script.push(next);
        }
        push(script, level);
    }
    push(normal, 0);
    out
}

fn subscript(c: char) -> Option<char> {
    Some(match c {
        '0'..='9' => char::from_u32('₀' as u32 + (c as u32 - '0' as u32))?,
        'a' => 'ₐ',
        'e' => 'ₑ',
        'h' => 'ₕ',
        'i' => 'ᵢ',
        'j' => 'ⱼ',
        'k' => 'ₖ',
        'l' => 'ₗ',
        'm' => 'ₘ',
        'n' => 'ₙ',
        'o' => 'ₒ',
        'p' => 'ₚ',
        'r' => 'ᵣ',
        's' => 'ₛ',
        't' => 'ₜ',
        'u' => 'ᵤ',
        'v' => 'ᵥ',
        'x' => 'ₓ',
        '+' => '₊',
        '-' => '₋',
        '=' => '₌',
        '(' => '₍',
        ')' => '₎',
        _ => return None,
    })
}

fn superscript(c: char) -> Option<char> {
    Some(match c {
        '0' => '⁰',
        '1' => '¹',
        '2' => '²',
        '3' => '³',
        '4'..='9' => char::from_u32('⁴' as u32 + (c as u32 - '4' as u32))?,
        '+' => '⁺',
        '-' | '−' => '⁻',
        'n' => 'ⁿ',
        'i' => 'ⁱ',
        _ => return None,
    })
}

/// The label as one Unicode string: scripts as Unicode sub- and
/// superscript characters where every character of the run has one, the
/// run written inline otherwise (`D_y` -> `Dy`, `k_n` -> `kₙ`,
/// `z_{inf}` -> `z∞`).
pub fn plain(label: &str) -> String {
    pieces(label)
        .into_iter()
        .map(|p| {
            if p.level == 0 {
                return p.text;
            }
            if p.text == "inf" || p.text == "∞" {
                return "∞".into();
            }
            let map = if p.level < 0 { subscript } else { superscript };
            p.text
                .chars()
                .map(map)
                .collect::<Option<String>>()
                .unwrap_or(p.text)
        })
        .collect()
}

/// Where a label sits relative to its anchor point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Align {
    /// The anchor is the label's top left (upright) or bottom left
    /// (reading upwards).
    Start,
    /// The anchor is the middle of the label's top edge (upright) or of
    /// its left edge (reading upwards).
    Centre,
}

/// Scale of a script against the normal text.
const SCRIPT: f64 = 0.7;

fn script_text(p: &Piece) -> &str {
    if p.level != 0 && p.text == "inf" {
        "∞"
    } else {
        &p.text
    }
}

/// Width in pixels of `label` drawn at `size` px.
pub fn label_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    label: &str,
    size: f64,
) -> Result<u32>
where
    DB::ErrorType: 'static,
{
    let mut w = 0;
    for p in pieces(label) {
        let s = if p.level == 0 { size } else { SCRIPT * size };
        let font = ("sans-serif", s).into_font();
        w += area.estimate_text_size(script_text(&p), &font.into())?.0;
    }
    Ok(w)
}

/// Draw `label` at `at` (pixels of `area`) in `size` px and `color`,
/// upright or reading upwards (`vertical`, as a y-axis title), with real
/// subscripts and superscripts.
pub fn draw_label<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    label: &str,
    at: (i32, i32),
    size: f64,
    align: Align,
    vertical: bool,
    color: &RGBColor,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let width = label_width(area, label, size)? as i32;
    let mut advance = match align {
        Align::Start => 0,
        Align::Centre => -width / 2,
    };
    for p in pieces(label) {
        let (s, drop) = match p.level {
            0 => (size, 0.0),
            l if l < 0 => (SCRIPT * size, 0.42 * size),
            _ => (SCRIPT * size, -0.12 * size),
        };
        let text = script_text(&p);
        let font = ("sans-serif", s).into_font();
        let w = area.estimate_text_size(text, &font.clone().into())?.0 as i32;
        let drop = drop.round() as i32;
        let (pos, style) = if vertical {
            (
                (at.0 + drop, at.1 - advance),
                font.transform(FontTransform::Rotate270).color(color),
            )
        } else {
            ((at.0 + advance, at.1 + drop), font.color(color))
        };
        area.draw(&Text::new(text.to_string(), pos, style))?;
        advance += w;
    }
    Ok(())
}

/// The axis titles of a chart on `area` whose plotting area covers the
/// backend pixels `plot` (plotters' `plotting_area().get_pixel_range()`):
/// `x` centred under it at the bottom of `area`, `y` reading upwards at its
/// left edge, both `size` px with real subscripts.
pub fn draw_axis_titles<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    plot: &(std::ops::Range<i32>, std::ops::Range<i32>),
    x: &str,
    y: &str,
    size: f64,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let base = area.get_base_pixel();
    let h = area.dim_in_pixel().1 as i32;
    let (px, py) = plot;
    let below = (1.45 * size).round() as i32;
    draw_label(
        area,
        x,
        ((px.start + px.end) / 2 - base.0, h - below),
        size,
        Align::Centre,
        false,
        &BLACK,
    )?;
    draw_label(
        area,
        y,
        (2, (py.start + py.end) / 2 - base.1),
        size,
        Align::Centre,
        true,
        &BLACK,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(text: &str, level: i8) -> Piece {
        Piece {
            text: text.into(),
            level,
        }
    }

    #[test]
    fn markup_splits_into_runs() {
        assert_eq!(pieces("D_y"), vec![p("D", 0), p("y", -1)]);
        assert_eq!(
            pieces("z - z_{inf} = A k_n^{-alpha}"),
            vec![
                p("z - z", 0),
                p("inf", -1),
                p(" = A k", 0),
                p("n", -1),
                p("-alpha", 1)
            ]
        );
        // an underscore before a space or at the end is text
        assert_eq!(pieces("a _ b_"), vec![p("a _ b_", 0)]);
    }

    #[test]
    fn plain_uses_unicode_scripts_where_they_exist() {
        assert_eq!(plain("k_n [m_0 g / σ_0]"), "kₙ [m₀ g / σ₀]");
        assert_eq!(plain("D_y"), "Dy");
        assert_eq!(plain("z_{inf}"), "z∞");
        assert_eq!(plain("k_n^{-2}"), "kₙ⁻²");
    }
}
