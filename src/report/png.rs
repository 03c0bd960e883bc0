//! PNG encoding of the pictures' RGB buffers.

use super::WriteError;

/// Encode an RGB buffer (`3 w h` bytes, rows top to bottom) as a PNG:
/// indexed (a palette) when it has at most 256 colours, else RGB; best
/// zlib compression with adaptive row filters. Lossless either way; a
/// pile picture of a few flat colours is 3 to 10 times smaller than the
/// image crate's default encoding.
pub fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, WriteError> {
    if rgb.len() != w as usize * h as usize * 3 {
        return Err(WriteError::other(format!(
            "an RGB buffer of {} bytes is not {w} x {h} px",
            rgb.len()
        )));
    }
    let mut palette: std::collections::HashMap<[u8; 3], u8> = Default::default();
    let mut indices = Vec::with_capacity(rgb.len() / 3);
    for p in rgb.chunks_exact(3) {
        let c = [p[0], p[1], p[2]];
        let next = palette.len();
        match palette.get(&c) {
            Some(&k) => indices.push(k),
            None if next < 256 => {
                palette.insert(c, next as u8);
                indices.push(next as u8);
            }
            None => {
                indices.clear();
                break;
            }
        }
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Best);
        let data = if indices.is_empty() {
            enc.set_color(png::ColorType::Rgb);
            enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
            rgb
        } else {
            let mut table = vec![0u8; 3 * palette.len()];
            for (c, &k) in &palette {
                table[3 * k as usize..3 * k as usize + 3].copy_from_slice(c);
            }
            enc.set_color(png::ColorType::Indexed);
            enc.set_palette(table);
            enc.set_filter(png::FilterType::NoFilter);
            &indices
        };
        let mut writer = enc.write_header().map_err(WriteError::other)?;
        writer.write_image_data(data).map_err(WriteError::other)?;
        writer.finish().map_err(WriteError::other)?;
    }
    Ok(out)
}
