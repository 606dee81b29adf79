//! Writing DGtal `.vol` files (Version 2 raw, Version 3 zlib). Reading them, and headerless
//! `.raw` files, is the image readers' job (`crate::image`: one reader per format; a volume
//! is their non-zero selection).

use super::Volume;
use crate::error::{Error, Result};
use flate2::write::ZlibEncoder;
use flate2::Compression;
use std::io::Write;
use std::path::Path;

/// Encoding of `.vol` voxel data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VolVersion {
    /// `Version: 2`: raw bytes.
    Raw2,
    /// `Version: 3`: zlib-compressed bytes.
    Zlib3,
}

impl Volume {
    /// Encodes the volume as `.vol` bytes with `Center-X/Y/Z` chosen so that reading it back
    /// restores the same origin (inside voxels are written as 1).
    pub fn to_vol_bytes(&self, version: VolVersion) -> Result<Vec<u8>> {
        let d = self.dims();
        let c = [0, 1, 2].map(|a| self.origin()[a] + (d[a] as i64 - 1) / 2);
        let mut out = format!(
            "Center-X: {}\nCenter-Y: {}\nCenter-Z: {}\nX: {}\nY: {}\nZ: {}\nVoxel-Size: 1\n\
             Alpha-Color: 0\nVoxel-Endian: 0\nInt-Endian: 0123\nVersion: {}\n.\n",
            c[0],
            c[1],
            c[2],
            d[0],
            d[1],
            d[2],
            if version == VolVersion::Raw2 { 2 } else { 3 }
        )
        .into_bytes();
        match version {
            VolVersion::Raw2 => out.extend_from_slice(self.data()),
            VolVersion::Zlib3 => {
                let mut enc = ZlibEncoder::new(out, Compression::default());
                enc.write_all(self.data())
                    .map_err(|e| Error::io("zlib encoding", e))?;
                out = enc.finish().map_err(|e| Error::io("zlib encoding", e))?;
            }
        }
        Ok(out)
    }

    /// Writes a `.vol` file.
    pub fn write_vol(&self, path: impl AsRef<Path>, version: VolVersion) -> Result<()> {
        let path = path.as_ref();
        let bytes = self.to_vol_bytes(version)?;
        std::fs::write(path, bytes).map_err(|e| Error::io(path.display(), e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::MAX_HEADER_BYTES;

    fn sample() -> Volume {
        let mut mask = vec![0u8; 5 * 4 * 3];
        for (i, m) in mask.iter_mut().enumerate() {
            *m = u8::from(i % 3 == 0);
        }
        Volume::from_mask([5, 4, 3], [-2, 7, 0], 1.0, &mask).unwrap()
    }

    #[test]
    fn vol_round_trip_in_both_versions() {
        let v = sample();
        for version in [VolVersion::Raw2, VolVersion::Zlib3] {
            let bytes = v.to_vol_bytes(version).unwrap();
            let w = Volume::parse_vol(&bytes).unwrap();
            assert_eq!(v, w);
        }
    }

    #[test]
    fn center_follows_dgtal_convention() {
        let hdr = "Center-X: 30\nCenter-Y: 30\nCenter-Z: 30\nX: 64\nY: 3\nZ: 2\nVersion: 2\n.\n";
        let mut bytes = hdr.as_bytes().to_vec();
        bytes.extend(std::iter::repeat_n(0u8, 64 * 3 * 2));
        let v = Volume::parse_vol(&bytes).unwrap();
        assert_eq!(v.origin(), [30 - 31, 30 - 1, 30]);
    }

    #[test]
    fn malformed_and_truncated_files_are_errors() {
        let v = sample();
        let good = v.to_vol_bytes(VolVersion::Zlib3).unwrap();
        let good2 = v.to_vol_bytes(VolVersion::Raw2).unwrap();
        let cases: Vec<Vec<u8>> = vec![
            Vec::new(),
            b"X: 2\nY: 2\nZ: 2\n".to_vec(),
            b"X: 2\nY: 2\nVersion: 2\n.\n\0\0\0\0".to_vec(),
            b"X: 2\nY: 2\nZ: 2\nVersion: 7\n.\n\0\0\0\0\0\0\0\0".to_vec(),
            b"X: 2\nY: -2\nZ: 2\nVersion: 2\n.\n".to_vec(),
            b"X: two\nY: 2\nZ: 2\nVersion: 2\n.\n".to_vec(),
            b"X: 2\nY: 2\nZ: 2\nVoxel-Size: 4\nVersion: 2\n.\n".to_vec(),
            b"garbage line\n.\n".to_vec(),
            b"X: 1000000\nY: 1000000\nZ: 1000000\nVersion: 3\n.\n".to_vec(),
            b"X: 99999999999999999999\nY: 1\nZ: 1\nVersion: 2\n.\n".to_vec(),
            good[..good.len() - 5].to_vec(),
            good2[..good2.len() - 1].to_vec(),
            [&good[..good.len() - 20], &[0xde, 0xad, 0xbe, 0xef][..]].concat(),
            vec![b'a'; MAX_HEADER_BYTES * 2],
        ];
        for (i, c) in cases.iter().enumerate() {
            assert!(Volume::parse_vol(c).is_err(), "case {i} should fail");
        }
        let absurd = Volume::parse_vol(&cases[8]).unwrap_err();
        assert!(matches!(absurd, Error::TooLarge(_)), "{absurd}");
    }

    #[test]
    fn raw_files_must_match_dims() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("v.raw");
        std::fs::write(&p, [0u8, 3, 0, 0, 1, 0, 0, 0]).unwrap();
        let v = Volume::read_raw(&p, [2, 2, 2], [0; 3], 0.5).unwrap();
        assert_eq!(v.inside_count(), 2);
        assert!(v.is_inside([1, 0, 0]));
        assert!(Volume::read_raw(&p, [3, 2, 2], [0; 3], 0.5).is_err());
    }
}
