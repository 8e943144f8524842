//! The one reader of input files (scene, base scene, campaign, sizing and target specs,
//! `campaign.json`): regular files of a bounded size only.
//!
//! A path that is a FIFO, a device (`/dev/zero`, `/dev/urandom`) or a directory is refused from
//! its metadata, before it is opened (opening a FIFO without a writer would block), and a
//! file larger than the limit is refused instead of being read to exhaustion (issue 16,
//! class 3). The read itself is bounded too, in case the file grows after the check.

use std::io::Read;
use std::path::Path;

use crate::error::SpecError;

/// Largest scene, campaign, sizing or target file accepted [bytes]: 16 MiB, far above any
/// hand-written spec (the largest ready campaign is a few kB).
pub const MAX_SPEC_BYTES: u64 = 16 << 20;

/// Largest `campaign.json` accepted [bytes]: it holds the campaign text and the base scene
/// text, each at most [`MAX_SPEC_BYTES`], plus a little description.
pub const MAX_META_BYTES: u64 = 2 * MAX_SPEC_BYTES + (1 << 20);

/// Reads the UTF-8 text of `path`, a regular file of at most `limit` bytes. `kind` names the
/// file in the message ("scene file", "campaign file").
pub fn read_text_limited(path: &Path, kind: &str, limit: u64) -> Result<String, SpecError> {
    let fail = |why: String| SpecError::io(format!("cannot read {kind} {}: {why}", path.display()));
    let meta = std::fs::metadata(path).map_err(|e| fail(e.to_string()))?;
    if !meta.is_file() {
        let what = file_kind(&meta);
        return Err(fail(format!(
            "it is {what}, not a regular file (only regular files are read)"
        )));
    }
    if meta.len() > limit {
        return Err(fail(format!(
            "it has {} bytes, more than the {limit} bytes allowed",
            meta.len()
        )));
    }
    let file = std::fs::File::open(path).map_err(|e| fail(e.to_string()))?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| fail(e.to_string()))?;
    if bytes.len() as u64 > limit {
        return Err(fail(format!("it grew beyond the {limit} bytes allowed")));
    }
    String::from_utf8(bytes).map_err(|e| {
        fail(format!(
            "it is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// Reads a scene, campaign, sizing or target file ([`read_text_limited`] with
/// [`MAX_SPEC_BYTES`]).
pub fn read_spec_text(path: &Path, kind: &str) -> Result<String, SpecError> {
    read_text_limited(path, kind, MAX_SPEC_BYTES)
}

/// What a non-regular file is, in words.
fn file_kind(meta: &std::fs::Metadata) -> &'static str {
    if meta.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "not a regular file"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_devices_directories_and_big_files() {
        let dir = tempfile::tempdir().unwrap();
        let e = read_spec_text(dir.path(), "scene file").unwrap_err();
        assert!(e.to_string().contains("a directory"), "{e}");
        #[cfg(unix)]
        {
            let e = read_spec_text(Path::new("/dev/zero"), "scene file").unwrap_err();
            assert!(e.to_string().contains("character device"), "{e}");
        }
        let big = dir.path().join("big.toml");
        std::fs::write(&big, vec![b'#'; 100]).unwrap();
        let e = read_text_limited(&big, "scene file", 99).unwrap_err();
        assert!(e.to_string().contains("100 bytes"), "{e}");
        assert_eq!(
            read_text_limited(&big, "scene file", 100).unwrap().len(),
            100
        );
        std::fs::write(&big, [0xff, 0xfe]).unwrap();
        let e = read_spec_text(&big, "scene file").unwrap_err();
        assert!(e.to_string().contains("not UTF-8"), "{e}");
    }
}
