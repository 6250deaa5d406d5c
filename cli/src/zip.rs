//! A minimal ZIP writer (deflate, no ZIP64) for the FMU archive: deterministic bytes (fixed
//! timestamps, entries in the order given), so the same inputs give the same FMU.

use std::io::Write;

/// One file of the archive.
pub struct Entry<'a> {
    /// The path inside the archive, `/`-separated.
    pub name: &'a str,
    pub data: &'a [u8],
    /// Unix permission bits (0o644, 0o755).
    pub mode: u32,
}

#[derive(Debug, thiserror::Error)]
pub enum ZipError {
    #[error("{name}: {bytes} bytes; a ZIP entry without ZIP64 holds less than 4 GiB")]
    TooLarge { name: String, bytes: usize },
    #[error("compressing {name}: {source}")]
    Deflate { name: String, source: std::io::Error },
}

/// 1980-01-01 00:00, the earliest DOS date: the archive does not depend on when it was made.
const DOS_DATE: u16 = (1 << 5) | 1;

/// The archive's bytes.
pub fn archive(entries: &[Entry]) -> Result<Vec<u8>, ZipError> {
    let mut out = Vec::new();
    let mut central = Vec::new();
    let u32_of = |name: &str, n: usize| {
        u32::try_from(n).map_err(|_| ZipError::TooLarge {
            name: name.into(),
            bytes: n,
        })
    };
    for e in entries {
        let mut z = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::best());
        let deflate = |source| ZipError::Deflate {
            name: e.name.into(),
            source,
        };
        z.write_all(e.data).map_err(deflate)?;
        let packed = z.finish().map_err(deflate)?;
        let crc = crc32fast::hash(e.data);
        let (size, csize, offset) = (
            u32_of(e.name, e.data.len())?,
            u32_of(e.name, packed.len())?,
            u32_of(e.name, out.len())?,
        );
        let name_len = u16::try_from(e.name.len()).map_err(|_| ZipError::TooLarge {
            name: e.name.into(),
            bytes: e.name.len(),
        })?;
        // Local file header.
        out.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        for v in [20u16, 0, 8, 0, DOS_DATE] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for v in [crc, csize, size] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&name_len.to_le_bytes());
        out.extend_from_slice(&0u16.to_le_bytes());
        out.extend_from_slice(e.name.as_bytes());
        out.extend_from_slice(&packed);
        // Its central directory record: made by Unix (3), version 2.0.
        central.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        for v in [(3u16 << 8) | 20, 20, 0, 8, 0, DOS_DATE] {
            central.extend_from_slice(&v.to_le_bytes());
        }
        for v in [crc, csize, size] {
            central.extend_from_slice(&v.to_le_bytes());
        }
        for v in [name_len, 0, 0, 0, 0] {
            central.extend_from_slice(&v.to_le_bytes());
        }
        central.extend_from_slice(&((0o100_000 | e.mode) << 16).to_le_bytes());
        central.extend_from_slice(&offset.to_le_bytes());
        central.extend_from_slice(e.name.as_bytes());
    }
    let count = u16::try_from(entries.len()).map_err(|_| ZipError::TooLarge {
        name: "the archive".into(),
        bytes: entries.len(),
    })?;
    let (cd_size, cd_offset) = (
        u32_of("the central directory", central.len())?,
        u32_of("the archive", out.len())?,
    );
    out.extend_from_slice(&central);
    out.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
    for v in [0u16, 0, count, count] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&cd_size.to_le_bytes());
    out.extend_from_slice(&cd_offset.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    Ok(out)
}
