//! The figure's bytes and their file: the PNG encoding of the bitmap, and the atomic write that
//! never leaves half a file.

use std::path::Path;

use super::FigureError;

/// 8-bit RGB pixels as a PNG file's bytes.
pub(super) fn encode_png(rgb: &[u8], (w, h): (u32, u32)) -> Result<Vec<u8>, png::EncodingError> {
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(rgb)?;
        writer.finish()?;
    }
    Ok(bytes)
}

/// Writes `bytes` to a temporary file beside `out`, then renames it over `out`: a reader sees
/// the old file or the whole new one, never part of it; on failure the temporary file is removed.
pub fn write_atomically(out: &Path, bytes: &[u8]) -> Result<(), FigureError> {
    let werr = |cause| FigureError::Write {
        path: out.to_path_buf(),
        cause,
    };
    let Some(name) = out.file_name() else {
        return Err(werr(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the path names no file",
        )));
    };
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp = out.with_file_name(tmp_name);
    let result = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, out));
    if let Err(e) = result {
        // The temporary file may not exist (the write failed at creation); either way none is left.
        let _ = std::fs::remove_file(&tmp);
        return Err(werr(e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_atomic_write_that_fails_leaves_no_file_behind() {
        let dir = std::env::temp_dir().join(format!("hydroplan-figure-unit-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("taken.png")).unwrap();
        // A directory stands where the file would go: the rename fails.
        let err = write_atomically(&dir.join("taken.png"), b"x").unwrap_err();
        assert!(err.to_string().contains("taken.png"), "{err}");
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, vec![std::ffi::OsString::from("taken.png")]);
        // A good write replaces the file whole.
        write_atomically(&dir.join("ok.svg"), b"old").unwrap();
        write_atomically(&dir.join("ok.svg"), b"new").unwrap();
        assert_eq!(std::fs::read(dir.join("ok.svg")).unwrap(), b"new");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
