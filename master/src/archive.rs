//! Unpacking `.fmu` and `.ssp` archives, which are untrusted input.
//!
//! The zip crate's own `extract` follows the archive's word: it creates the
//! symbolic links an archive declares (pointing anywhere), and it
//! pre-allocates what an entry claims to hold (a symlink entry declaring
//! 16 TiB aborts the process). Here, instead:
//! - every entry must stay inside the destination folder (no absolute path,
//!   no `..` that climbs out of it);
//! - only regular files and folders are unpacked: a symbolic link (or any
//!   other special entry) is refused, naming the entry, before any of its
//!   bytes are read;
//! - the total of what is actually inflated, and the number of entries, are
//!   capped, and the cap is checked while inflating (a zip bomb stops at the
//!   cap, whatever sizes its headers declare);
//! - nothing is written through what is already there: an entry that
//!   collides with an earlier one of the same name is refused.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Read, Seek};
use std::path::Path;

/// What an archive may expand to. The defaults are generous for any real
/// FMU (the shipped ones expand to under 2 MB; large third-party FMUs with
/// several platforms' binaries and resources reach a few hundred MB).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Total bytes of all unpacked files, counted as they are inflated.
    pub max_total_bytes: u64,
    /// Number of entries (files and folders).
    pub max_entries: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_total_bytes: 1 << 30,
            max_entries: 100_000,
        }
    }
}

/// Unpack the zip archive `reader` into the existing, empty folder `dest`.
/// The error is a sentence that names the offending entry; the caller adds
/// which archive it was.
pub fn unpack<R: Read + Seek>(reader: R, dest: &Path, limits: &Limits) -> Result<(), String> {
    let mut archive = zip::ZipArchive::new(reader)
        .map_err(|e| format!("cannot read it as a zip archive ({e})"))?;
    if archive.len() > limits.max_entries {
        return Err(format!(
            "it has {} entries, more than the limit of {}",
            archive.len(),
            limits.max_entries
        ));
    }
    let mut budget = limits.max_total_bytes;
    for index in 0..archive.len() {
        let mut entry = archive
            .by_index(index)
            .map_err(|e| format!("cannot read entry {index}: {e}"))?;
        let name = entry.name().to_string();
        let shown = excerpt(&name);
        let Some(relative) = entry.enclosed_name() else {
            return Err(format!(
                "entry `{shown}` has an absolute path or one that leaves the archive's folder"
            ));
        };
        if entry.is_symlink() {
            return Err(format!(
                "entry `{shown}` is a symbolic link; an archive may hold only files and folders"
            ));
        }
        if let Some(mode) = entry.unix_mode() {
            let kind = mode & 0o170000;
            let regular_or_folder = kind == 0 || kind == 0o100000 || kind == 0o040000;
            if !regular_or_folder {
                return Err(format!(
                    "entry `{shown}` is a special file (mode {mode:o}); an archive may hold only files and folders"
                ));
            }
        }
        let target = dest.join(&relative);
        if entry.is_dir() {
            fs::create_dir_all(&target)
                .map_err(|e| format!("cannot create the folder of entry `{shown}`: {e}"))?;
            continue;
        }
        if let Some(parent) = target.parent() {
            fs::create_dir_all(parent)
                .map_err(|e| format!("cannot create the folder of entry `{shown}`: {e}"))?;
        }
        // create_new: never write through anything already there (an
        // earlier entry of the same name, file or folder).
        let mut file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&target)
            .map_err(|e| match e.kind() {
                io::ErrorKind::AlreadyExists => {
                    format!("entry `{shown}` collides with another entry of the same name")
                }
                _ => format!("cannot write entry `{shown}`: {e}"),
            })?;
        // One byte more than the budget tells "fits exactly" from "too big".
        let written = io::copy(&mut (&mut entry).take(budget + 1), &mut file)
            .map_err(|e| format!("cannot unpack entry `{shown}`: {e}"))?;
        if written > budget {
            drop(file);
            let _ = fs::remove_file(&target);
            return Err(format!(
                "it expands to more than the limit of {} bytes (reached in entry `{shown}`)",
                limits.max_total_bytes
            ));
        }
        budget -= written;
    }
    Ok(())
}

/// Unpack the archive at `path` into `dest` (see [`unpack`]).
pub fn unpack_file(path: &Path, dest: &Path, limits: &Limits) -> Result<(), String> {
    let file = File::open(path).map_err(|e| format!("cannot open it: {e}"))?;
    unpack(file, dest, limits)
}

/// `relative`, a path written in a system description (a component's FMU,
/// a parameter file), joined to `base`, the folder of that description (or
/// of the unpacked `.ssp`), if it stays inside: an absolute path, or one
/// whose `..` climbs above `base`, is refused. Lexical on purpose: archives
/// are unpacked without symbolic links, so no component of the result can
/// lead elsewhere; in a local folder, links are the user's own choice.
pub fn resolve_inside(base: &Path, relative: &str) -> Result<std::path::PathBuf, String> {
    use std::path::Component;
    let path = Path::new(relative);
    let mut depth = 0usize;
    for part in path.components() {
        match part {
            Component::Normal(_) => depth += 1,
            Component::CurDir => {}
            Component::ParentDir if depth > 0 => depth -= 1,
            Component::ParentDir | Component::RootDir | Component::Prefix(_) => {
                return Err(format!(
                    "`{}` leaves the system's folder (only paths inside it are allowed)",
                    excerpt(relative)
                ))
            }
        }
    }
    Ok(base.join(path))
}

/// At most 120 characters of a text that comes from an archive, for a
/// message: a crafted name or file must not flood the terminal.
pub fn excerpt(text: &str) -> String {
    const MAX: usize = 120;
    if text.chars().count() <= MAX {
        return text.escape_debug().to_string();
    }
    let head: String = text.chars().take(MAX).collect();
    format!(
        "{}... ({} characters in all)",
        head.escape_debug(),
        text.chars().count()
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Cursor, Write};
    use zip::write::SimpleFileOptions;

    fn archive(build: impl FnOnce(&mut zip::ZipWriter<Cursor<Vec<u8>>>)) -> Vec<u8> {
        let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
        build(&mut zip);
        zip.finish().unwrap().into_inner()
    }

    fn deflated() -> SimpleFileOptions {
        SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated)
    }

    fn unpack_bytes(bytes: Vec<u8>, limits: &Limits) -> (tempfile::TempDir, Result<(), String>) {
        let dir = tempfile::tempdir().unwrap();
        let result = unpack(Cursor::new(bytes), dir.path(), limits);
        (dir, result)
    }

    #[test]
    fn unpacks_files_and_folders_of_a_plain_archive() {
        let bytes = archive(|z| {
            z.start_file("modelDescription.xml", deflated()).unwrap();
            z.write_all(b"<fmiModelDescription/>").unwrap();
            z.add_directory("resources/", deflated()).unwrap();
            z.start_file("binaries/linux64/m.so", deflated()).unwrap();
            z.write_all(&[7u8; 1000]).unwrap();
        });
        let (dir, result) = unpack_bytes(bytes, &Limits::default());
        result.unwrap();
        assert_eq!(
            fs::read(dir.path().join("modelDescription.xml")).unwrap(),
            b"<fmiModelDescription/>"
        );
        assert!(dir.path().join("resources").is_dir());
        assert_eq!(
            fs::read(dir.path().join("binaries/linux64/m.so")).unwrap(),
            [7u8; 1000]
        );
    }

    #[test]
    fn a_symbolic_link_is_refused_and_nothing_is_created_for_it() {
        let bytes = archive(|z| {
            z.add_symlink("modelDescription.xml", "/etc/passwd", deflated())
                .unwrap();
        });
        let (dir, result) = unpack_bytes(bytes, &Limits::default());
        let message = result.unwrap_err();
        assert!(
            message.contains("`modelDescription.xml` is a symbolic link"),
            "{message}"
        );
        assert!(fs::symlink_metadata(dir.path().join("modelDescription.xml")).is_err());
    }

    #[test]
    fn a_symbolic_link_declaring_a_huge_size_is_refused_without_allocating() {
        // The link's target text is what the entry "contains"; a forged
        // header can declare any size for it. Refusing the entry before
        // reading it is what keeps this from aborting on allocation.
        let mut bytes = archive(|z| {
            z.add_symlink(
                "binaries/linux64/m.so",
                "/usr/lib/x.so",
                SimpleFileOptions::default(),
            )
            .unwrap();
        });
        forge_uncompressed_sizes(&mut bytes, 0xFFFF_FFF0);
        let (_dir, result) = unpack_bytes(bytes, &Limits::default());
        let message = result.unwrap_err();
        assert!(
            message.contains("symbolic link") || message.contains("cannot read entry"),
            "{message}"
        );
    }

    /// Overwrite the uncompressed-size field of every local and central
    /// header (the zip format's own layout: local header signature
    /// PK\x03\x04 with the size at offset 22, central PK\x01\x02 at 24).
    fn forge_uncompressed_sizes(bytes: &mut [u8], size: u32) {
        let mut i = 0;
        while i + 4 <= bytes.len() {
            let offset = match &bytes[i..i + 4] {
                b"PK\x03\x04" => Some(22),
                b"PK\x01\x02" => Some(24),
                _ => None,
            };
            if let Some(o) = offset {
                bytes[i + o..i + o + 4].copy_from_slice(&size.to_le_bytes());
            }
            i += 1;
        }
    }

    #[test]
    fn paths_that_leave_the_folder_are_refused() {
        for evil in ["../outside.txt", "/tmp/absolute.txt", "a/../../outside.txt"] {
            let bytes = archive(|z| {
                z.start_file(evil, deflated()).unwrap();
                z.write_all(b"x").unwrap();
            });
            let (dir, result) = unpack_bytes(bytes, &Limits::default());
            let message = result.unwrap_err();
            assert!(message.contains(&format!("`{evil}`")), "{message}");
            assert!(message.contains("leaves the archive's folder"), "{message}");
            assert!(!dir.path().parent().unwrap().join("outside.txt").exists());
        }
    }

    #[test]
    fn a_zip_bomb_stops_at_the_cap_while_inflating() {
        // 8 MiB of zeros deflate to a few kB; with a 1 MiB cap the unpacking
        // must stop, and must not leave the oversized file behind.
        let bytes = archive(|z| {
            z.start_file("resources/zeros.bin", deflated()).unwrap();
            z.write_all(&vec![0u8; 8 << 20]).unwrap();
        });
        assert!(
            bytes.len() < 100_000,
            "the bomb is small: {} bytes",
            bytes.len()
        );
        let limits = Limits {
            max_total_bytes: 1 << 20,
            ..Limits::default()
        };
        let (dir, result) = unpack_bytes(bytes, &limits);
        let message = result.unwrap_err();
        assert!(
            message.contains("more than the limit of 1048576 bytes"),
            "{message}"
        );
        assert!(message.contains("resources/zeros.bin"), "{message}");
        assert!(!dir.path().join("resources/zeros.bin").exists());
    }

    #[test]
    fn the_cap_counts_all_entries_together_and_an_exact_fit_passes() {
        let two = |each: usize| {
            archive(|z| {
                for name in ["a.bin", "b.bin"] {
                    z.start_file(name, deflated()).unwrap();
                    z.write_all(&vec![1u8; each]).unwrap();
                }
            })
        };
        let limits = Limits {
            max_total_bytes: 2000,
            ..Limits::default()
        };
        unpack_bytes(two(1000), &limits).1.unwrap();
        let message = unpack_bytes(two(1001), &limits).1.unwrap_err();
        assert!(message.contains("`b.bin`"), "{message}");
    }

    #[test]
    fn too_many_entries_are_refused_before_unpacking() {
        let bytes = archive(|z| {
            for i in 0..5 {
                z.start_file(format!("f{i}"), deflated()).unwrap();
            }
        });
        let limits = Limits {
            max_entries: 4,
            ..Limits::default()
        };
        let (dir, result) = unpack_bytes(bytes, &limits);
        assert!(result
            .unwrap_err()
            .contains("5 entries, more than the limit of 4"));
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn a_file_over_an_entry_of_the_same_name_is_refused() {
        // The zip crate keeps one central-directory entry per name, so a
        // collision can only come from a folder and a file of one name.
        let bytes = archive(|z| {
            z.add_directory("data/", deflated()).unwrap();
            z.start_file("data", deflated()).unwrap();
            z.write_all(b"x").unwrap();
        });
        let (dir, result) = unpack_bytes(bytes, &Limits::default());
        let message = result.unwrap_err();
        assert!(
            message.contains("`data` collides with another entry"),
            "{message}"
        );
        assert!(dir.path().join("data").is_dir());
    }

    #[test]
    fn description_paths_must_stay_inside_their_folder() {
        let base = Path::new("/systems/x");
        assert_eq!(
            resolve_inside(base, "resources/a.fmu").unwrap(),
            base.join("resources/a.fmu")
        );
        assert_eq!(
            resolve_inside(base, "./resources/../b.ssv").unwrap(),
            base.join("./resources/../b.ssv")
        );
        for evil in ["../../etc/passwd", "/etc/passwd", "a/../../b.fmu", ".."] {
            let message = resolve_inside(base, evil).unwrap_err();
            assert!(
                message.contains("leaves the system's folder"),
                "{evil}: {message}"
            );
        }
    }

    #[test]
    fn excerpts_are_short_and_escaped() {
        assert_eq!(excerpt("a\nb"), "a\\nb");
        let long = "x".repeat(5000);
        let e = excerpt(&long);
        assert!(e.len() < 200, "{e}");
        assert!(e.ends_with("(5000 characters in all)"));
    }
}
