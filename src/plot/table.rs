//! A table as a PNG: a title, a shaded header row and rows of text cells, each column as wide
//! as its widest cell, so that a sweep's numbers can be read at a glance.

use anyhow::{anyhow, bail};
use plotters::prelude::*;
use std::path::Path;

use super::{FONT_FAMILY, save_atomically};

const FONT_PX: u32 = 15;
const TITLE_PX: u32 = 17;
const ROW_PX: u32 = 24;
const PAD_PX: u32 = 10;
const MARGIN_PX: u32 = 16;
/// From a row's top to its text's, which centres the text in the row.
const TEXT_TOP_PX: u32 = (ROW_PX - FONT_PX) / 2;
const HEADER_FILL: RGBColor = RGBColor(222, 226, 232);
const STRIPE_FILL: RGBColor = RGBColor(244, 246, 248);

/// Width in pixels of `text` at `size`.
fn text_width(text: &str, size: u32) -> anyhow::Result<u32> {
    let font = (FONT_FAMILY, size).into_font();
    let (width, _) = font
        .box_size(text)
        .map_err(|e| anyhow!("measuring text: {e:?}"))?;
    Ok(width)
}

/// Renders `header` and `rows` (each as long as the header) under `title` to a PNG at `path`,
/// atomically.
pub fn save_table_png(
    title: &str,
    header: &[String],
    rows: &[Vec<String>],
    path: &Path,
) -> anyhow::Result<()> {
    if let Some(row) = rows.iter().find(|r| r.len() != header.len()) {
        bail!(
            "a table row has {} cells for {} columns",
            row.len(),
            header.len()
        );
    }
    save_atomically(path, |file| {
        let mut widths = Vec::with_capacity(header.len());
        for (c, name) in header.iter().enumerate() {
            let mut w = text_width(name, FONT_PX)?;
            for row in rows {
                w = w.max(text_width(&row[c], FONT_PX)?);
            }
            widths.push(w + 2 * PAD_PX);
        }
        let table_width: u32 = widths.iter().sum();
        let width = 2 * MARGIN_PX + table_width.max(text_width(title, TITLE_PX)?);
        let top = MARGIN_PX + ROW_PX + PAD_PX;
        let height = top + ROW_PX * (rows.len() as u32 + 1) + MARGIN_PX;
        let root = BitMapBackend::new(file, (width, height)).into_drawing_area();
        let draw_err = |e| anyhow!("drawing the table: {e:?}");
        root.fill(&WHITE).map_err(draw_err)?;
        let at = |x: u32, y: u32| (x as i32, y as i32);
        root.draw_text(
            title,
            &(FONT_FAMILY, TITLE_PX).into_font().color(&BLACK),
            at(MARGIN_PX, MARGIN_PX),
        )
        .map_err(draw_err)?;
        let style = (FONT_FAMILY, FONT_PX).into_font().color(&BLACK);
        for (r, cells) in std::iter::once(header)
            .chain(rows.iter().map(Vec::as_slice))
            .enumerate()
        {
            let y = top + ROW_PX * r as u32;
            let fill = match r {
                0 => Some(HEADER_FILL),
                r if r % 2 == 0 => Some(STRIPE_FILL),
                _ => None,
            };
            if let Some(fill) = fill {
                let corners = [at(MARGIN_PX, y), at(MARGIN_PX + table_width, y + ROW_PX)];
                root.draw(&Rectangle::new(corners, fill.filled()))
                    .map_err(draw_err)?;
            }
            let mut x = MARGIN_PX;
            for (cell, w) in cells.iter().zip(&widths) {
                root.draw_text(cell, &style, at(x + PAD_PX, y + TEXT_TOP_PX))
                    .map_err(draw_err)?;
                x += w;
            }
        }
        root.present().map_err(draw_err)?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png_size(path: &Path) -> (u32, u32) {
        let bytes = std::fs::read(path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let word = |k: usize| u32::from_be_bytes(bytes[k..k + 4].try_into().unwrap());
        (word(16), word(20))
    }

    #[test]
    fn columns_fit_their_widest_cell_and_rows_add_height() {
        let dir = std::env::temp_dir().join(format!("isph-table-{}", std::process::id()));
        let header: Vec<String> = ["point", "run-up (m)"].map(String::from).to_vec();
        let short = vec![vec!["0".to_string(), "629".to_string()]];
        let long = vec![
            vec![
                "0".to_string(),
                "629 ± 14 (549–743), a much longer cell".to_string(),
            ],
            vec!["1".to_string(), "840".to_string()],
        ];
        let (a, b) = (dir.join("short.png"), dir.join("long.png"));
        save_table_png("t", &header, &short, &a).unwrap();
        save_table_png("t", &header, &long, &b).unwrap();
        let ((wa, ha), (wb, hb)) = (png_size(&a), png_size(&b));
        assert!(wb > wa + 100, "{wa} → {wb}");
        assert_eq!(hb, ha + ROW_PX);
        let ragged = vec![vec!["only one".to_string()]];
        assert!(save_table_png("t", &header, &ragged, &dir.join("bad.png")).is_err());
        assert!(!dir.join("bad.png").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
