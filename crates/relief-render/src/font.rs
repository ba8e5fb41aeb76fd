//! A built-in 5x7 bitmap font for labels on RGBA pixels (the viewer's overlay, `relief demo`'s
//! contact sheet), so that nothing needs a font file. Upper-case letters, digits and the
//! punctuation the viewer's status line and help use; lower case is drawn as upper case and
//! anything else as a blank.

/// Glyph width in font pixels.
pub const GLYPH_W: u32 = 5;
/// Glyph height in font pixels.
pub const GLYPH_H: u32 = 7;
/// Horizontal advance per character, in font pixels (one blank column).
pub const ADVANCE: u32 = GLYPH_W + 1;

/// Rows top to bottom; bit 4 is the leftmost column.
#[rustfmt::skip]
fn glyph(c: char) -> [u8; 7] {
    match c.to_ascii_uppercase() {
        'A' => [14, 17, 17, 31, 17, 17, 17],
        'B' => [30, 17, 17, 30, 17, 17, 30],
        'C' => [14, 17, 16, 16, 16, 17, 14],
        'D' => [28, 18, 17, 17, 17, 18, 28],
        'E' => [31, 16, 16, 30, 16, 16, 31],
        'F' => [31, 16, 16, 30, 16, 16, 16],
        'G' => [14, 17, 16, 23, 17, 17, 15],
        'H' => [17, 17, 17, 31, 17, 17, 17],
        'I' => [14, 4, 4, 4, 4, 4, 14],
        'J' => [7, 2, 2, 2, 2, 18, 12],
        'K' => [17, 18, 20, 24, 20, 18, 17],
        'L' => [16, 16, 16, 16, 16, 16, 31],
        'M' => [17, 27, 21, 21, 17, 17, 17],
        'N' => [17, 17, 25, 21, 19, 17, 17],
        'O' => [14, 17, 17, 17, 17, 17, 14],
        'P' => [30, 17, 17, 30, 16, 16, 16],
        'Q' => [14, 17, 17, 17, 21, 18, 13],
        'R' => [30, 17, 17, 30, 20, 18, 17],
        'S' => [15, 16, 16, 14, 1, 1, 30],
        'T' => [31, 4, 4, 4, 4, 4, 4],
        'U' => [17, 17, 17, 17, 17, 17, 14],
        'V' => [17, 17, 17, 17, 17, 10, 4],
        'W' => [17, 17, 17, 21, 21, 21, 10],
        'X' => [17, 17, 10, 4, 10, 17, 17],
        'Y' => [17, 17, 10, 4, 4, 4, 4],
        'Z' => [31, 1, 2, 4, 8, 16, 31],
        '0' => [14, 17, 19, 21, 25, 17, 14],
        '1' => [4, 12, 4, 4, 4, 4, 14],
        '2' => [14, 17, 1, 2, 4, 8, 31],
        '3' => [31, 2, 4, 2, 1, 17, 14],
        '4' => [2, 6, 10, 18, 31, 2, 2],
        '5' => [31, 16, 30, 1, 1, 17, 14],
        '6' => [6, 8, 16, 30, 17, 17, 14],
        '7' => [31, 1, 2, 4, 8, 8, 8],
        '8' => [14, 17, 17, 14, 17, 17, 14],
        '9' => [14, 17, 17, 15, 1, 2, 12],
        '-' => [0, 0, 0, 31, 0, 0, 0],
        '+' => [0, 4, 4, 31, 4, 4, 0],
        '=' => [0, 0, 31, 0, 31, 0, 0],
        '.' => [0, 0, 0, 0, 0, 12, 12],
        ',' => [0, 0, 0, 0, 12, 4, 8],
        ':' => [0, 12, 12, 0, 12, 12, 0],
        ';' => [0, 12, 12, 0, 12, 4, 8],
        '(' => [2, 4, 8, 8, 8, 4, 2],
        ')' => [8, 4, 2, 2, 2, 4, 8],
        '[' => [14, 8, 8, 8, 8, 8, 14],
        ']' => [14, 2, 2, 2, 2, 2, 14],
        '{' => [6, 8, 8, 16, 8, 8, 6],
        '}' => [12, 2, 2, 1, 2, 2, 12],
        '<' => [2, 4, 8, 16, 8, 4, 2],
        '>' => [8, 4, 2, 1, 2, 4, 8],
        '/' => [1, 1, 2, 4, 8, 16, 16],
        '%' => [24, 25, 2, 4, 8, 19, 3],
        '|' => [4, 4, 4, 4, 4, 4, 4],
        '_' => [0, 0, 0, 0, 0, 0, 31],
        '\'' => [4, 4, 8, 0, 0, 0, 0],
        '?' => [14, 17, 1, 2, 4, 0, 4],
        '!' => [4, 4, 4, 4, 4, 0, 4],
        '*' => [0, 4, 21, 14, 21, 4, 0],
        '#' => [10, 10, 31, 10, 31, 10, 10],
        _ => [0; 7],
    }
}

/// Width in pixels of `text` drawn at `scale` (no trailing blank column).
#[must_use]
pub fn text_width(text: &str, scale: u32) -> u32 {
    let n = text.chars().count() as u32;
    (n * ADVANCE).saturating_sub(1) * scale
}

/// Draws `text` into the RGBA8 picture `pixels` (`width` pixels per row, row 0 at the top) with
/// its top-left corner at `(x, y)`, each font pixel a `scale x scale` square of `color`. Parts
/// outside the picture are clipped.
pub fn draw_text(pixels: &mut [u8], width: u32, x: i64, y: i64, text: &str, scale: u32, color: [u8; 4]) {
    let height = (pixels.len() / 4) as i64 / i64::from(width.max(1));
    let s = i64::from(scale.max(1));
    for (k, c) in text.chars().enumerate() {
        let gx = x + k as i64 * i64::from(ADVANCE) * s;
        for (row, bits) in glyph(c).iter().enumerate() {
            for col in 0..GLYPH_W as i64 {
                if bits & (1 << (GLYPH_W as i64 - 1 - col)) == 0 {
                    continue;
                }
                for dy in 0..s {
                    for dx in 0..s {
                        let (px, py) = (gx + col * s + dx, y + row as i64 * s + dy);
                        if px >= 0 && py >= 0 && px < i64::from(width) && py < height {
                            let i = ((py * i64::from(width) + px) * 4) as usize;
                            pixels[i..i + 4].copy_from_slice(&color);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lit(px: &[u8]) -> usize {
        px.chunks_exact(4).filter(|p| p[3] != 0).count()
    }

    #[test]
    fn glyphs_land_where_asked_and_clip_at_the_border() {
        let (w, h) = (40u32, 12u32);
        let mut px = vec![0u8; (w * h * 4) as usize];
        draw_text(&mut px, w, 1, 2, "T", 1, [255; 4]);
        // T: the full top bar at row 2, columns 1..=5, then the stem at column 3.
        for x in 1..=5 {
            assert_eq!(px[((2 * w + x) * 4 + 3) as usize], 255, "bar at x = {x}");
        }
        assert_eq!(px[((5 * w + 3) * 4 + 3) as usize], 255, "stem");
        assert_eq!(px[((5 * w + 2) * 4 + 3) as usize], 0, "beside the stem");
        assert_eq!(lit(&px), 5 + 6);
        // Far off the picture draws nothing and does not panic.
        let before = px.clone();
        draw_text(&mut px, w, -100, 50, "HELLO", 3, [9; 4]);
        draw_text(&mut px, w, 38, 10, "W", 2, [9; 4]);
        assert_ne!(px, before, "the corner W is partly inside");
    }

    #[test]
    fn draws_known_glyph_and_clips() {
        // Moved with the font from relief-cli, whose demo labels its contact sheet with it.
        let (w, h) = (8u32, 9u32);
        let mut px = vec![0u8; (w * h * 4) as usize];
        draw_text(&mut px, w, 1, 1, "L", 1, [255; 4]);
        let on = |x: u32, y: u32| px[((y * w + x) * 4) as usize] == 255;
        // L: the left column down all seven rows, the bottom row across five.
        assert!((1..8).all(|y| on(1, y)));
        assert!((1..6).all(|x| on(x, 7)));
        assert!(!on(2, 3) && !on(0, 0) && !on(6, 7));
        assert_eq!(px.iter().filter(|&&b| b == 255).count(), 11 * 4);
        // Far outside the buffer: nothing drawn, no panic.
        let before = px.clone();
        draw_text(&mut px, w, -100, 50, "WWW", 3, [7; 4]);
        draw_text(&mut px, w, 6, 6, "8", 4, [9; 4]);
        assert_eq!(px[..4 * 6 * w as usize], before[..4 * 6 * w as usize]);
        assert_eq!(text_width("AB", 2), 22);
        assert_eq!(text_width("", 2), 0);
    }

    #[test]
    fn lower_case_reads_as_upper_case_and_unknown_characters_are_blank() {
        assert_eq!(glyph('p'), glyph('P'));
        assert_eq!(glyph('\u{e9}'), [0; 7]);
        assert_eq!(text_width("ab", 2), (2 * ADVANCE - 1) * 2);
        assert_eq!(text_width("", 2), 0);
        // Every character the help and status lines use has a glyph.
        for c in "abcdefghijklmnopqrstuvwxyz0123456789-+=.,:;()[]{}<>/%|_'?!*#".chars() {
            assert_ne!(glyph(c), [0; 7], "{c}");
        }
    }
}
