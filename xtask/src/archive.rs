//! Writing a zip archive (an FMU) atomically: readers of the destination
//! path see either the previous archive or the complete new one, never a
//! half-written file, even if packaging fails or is interrupted.

use anyhow::{bail, Context, Result};
use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipWriter};

/// One file of the archive.
pub struct Entry {
    /// Path inside the archive, `/`-separated.
    pub name: String,
    pub source: Source,
    /// Unix permission bits recorded in the archive.
    pub mode: u32,
}

pub enum Source {
    Bytes(Vec<u8>),
    /// Streamed from disk, so large resource files are not held in memory.
    File(PathBuf),
}

/// Writes `entries` to a zip at `dest` and returns its size in bytes.
pub fn write_atomically(dest: &Path, entries: &[Entry]) -> Result<u64> {
    let (Some(dir), Some(file_name)) = (dest.parent(), dest.file_name()) else {
        bail!("{} is not a file path", dest.display());
    };
    fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;

    // Same folder as `dest`, so the rename cannot cross file systems; the
    // pid keeps two concurrent runs from writing the same temporary file.
    let tmp = dir.join(format!(
        ".{}.{}.tmp",
        file_name.to_string_lossy(),
        std::process::id()
    ));
    let written = write_zip(&tmp, entries)
        .with_context(|| format!("writing {}", tmp.display()))
        .and_then(|()| {
            fs::rename(&tmp, dest)
                .with_context(|| format!("renaming {} to {}", tmp.display(), dest.display()))
        });
    if let Err(err) = written {
        let _ = fs::remove_file(&tmp);
        return Err(err);
    }
    Ok(fs::metadata(dest)
        .with_context(|| format!("reading {}", dest.display()))?
        .len())
}

fn write_zip(path: &Path, entries: &[Entry]) -> Result<()> {
    let file = File::create(path)?;
    let mut zip = ZipWriter::new(BufWriter::new(file));
    for entry in entries {
        let options = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .unix_permissions(entry.mode);
        zip.start_file(entry.name.as_str(), options)
            .with_context(|| format!("adding `{}`", entry.name))?;
        match &entry.source {
            Source::Bytes(bytes) => zip.write_all(bytes),
            Source::File(source) => {
                File::open(source).and_then(|mut file| io::copy(&mut file, &mut zip).map(drop))
            }
        }
        .with_context(|| format!("adding `{}`", entry.name))?;
    }
    let file = zip
        .finish()?
        .into_inner()
        .map_err(io::IntoInnerError::into_error)?;
    // Flush to disk before the rename makes the archive visible: otherwise a
    // crash could leave an empty file under the final name.
    file.sync_all()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    #[test]
    fn writes_a_readable_zip_and_replaces_the_old_one() {
        let dir = std::env::temp_dir().join(format!("xtask-archive-test-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        let resource = dir.join("table.csv");
        fs::write(&resource, "t,p\n0,1\n").unwrap();
        let dest = dir.join("out").join("m.fmu");
        fs::create_dir_all(dest.parent().unwrap()).unwrap();
        fs::write(&dest, "old").unwrap();

        let entries = [
            Entry {
                name: "modelDescription.xml".into(),
                source: Source::Bytes(b"<fmiModelDescription/>".to_vec()),
                mode: 0o644,
            },
            Entry {
                name: "resources/table.csv".into(),
                source: Source::File(resource.clone()),
                mode: 0o644,
            },
        ];
        let size = write_atomically(&dest, &entries).unwrap();
        assert_eq!(size, fs::metadata(&dest).unwrap().len());

        let mut zip = zip::ZipArchive::new(File::open(&dest).unwrap()).unwrap();
        let mut text = String::new();
        zip.by_name("resources/table.csv")
            .unwrap()
            .read_to_string(&mut text)
            .unwrap();
        assert_eq!(text, "t,p\n0,1\n");
        assert_eq!(zip.len(), 2);
        // No temporary file left behind.
        assert_eq!(fs::read_dir(dest.parent().unwrap()).unwrap().count(), 1);

        // A failing write leaves the existing archive alone and no temp file.
        let missing = [Entry {
            name: "x".into(),
            source: Source::File(dir.join("missing")),
            mode: 0o644,
        }];
        assert!(write_atomically(&dest, &missing).is_err());
        assert!(zip::ZipArchive::new(File::open(&dest).unwrap()).is_ok());
        assert_eq!(fs::read_dir(dest.parent().unwrap()).unwrap().count(), 1);

        fs::remove_dir_all(&dir).unwrap();
    }
}
