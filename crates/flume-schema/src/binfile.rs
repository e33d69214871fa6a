//! The one place that knows the binary encoding (docs/formats.md, "Binary files").
//!
//! Layout: 8 magic bytes naming the kind of file, the format version (u32 little endian), the
//! payload length in bytes (u64 little endian), then the payload, currently bincode 2 (standard
//! configuration) of a serde value. bincode is unmaintained and 3.0.0 is a tombstone, so nothing
//! outside this module may name it: swapping the encoding means changing `encode`/`decode` here
//! and bumping the format versions.

use serde::Serialize;
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

/// Size of the fixed header: magic, version, payload length.
pub const HEADER_LEN: usize = 8 + 4 + 8;

/// The identity of a binary file kind.
#[derive(Debug, Clone, Copy)]
pub struct Kind {
    pub magic: [u8; 8],
    pub version: u32,
    /// Human name used in messages ("inlet grid", "particle file").
    pub what: &'static str,
}

#[derive(Debug, thiserror::Error)]
pub enum BinError {
    /// The I/O error is part of the message, not a `source`: a chain printed with `{:#}` would
    /// say it twice.
    #[error("{path}: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error(
        "{path}: not recognised as the {what} file it should be (magic bytes {found:?}, expected {expected:?})"
    )]
    Magic {
        path: PathBuf,
        what: &'static str,
        found: String,
        expected: String,
    },
    #[error(
        "{path}: {what} format version {found}, but this build reads version {expected}; regenerate the file with this version of the tools"
    )]
    Version {
        path: PathBuf,
        what: &'static str,
        found: u32,
        expected: u32,
    },
    #[error("{path}: truncated {what} file: header says {expected} payload bytes, found {found}")]
    Truncated {
        path: PathBuf,
        what: &'static str,
        expected: u64,
        found: u64,
    },
    #[error("{path}: corrupt {what} payload: {message}")]
    Corrupt {
        path: PathBuf,
        what: &'static str,
        message: String,
    },
}

fn encode<T: Serialize>(value: &T) -> Result<Vec<u8>, String> {
    bincode::serde::encode_to_vec(value, bincode::config::standard()).map_err(|e| e.to_string())
}

/// The payload's length in bytes, by an encoding pass that keeps nothing.
fn encoded_len<T: Serialize>(value: &T) -> Result<usize, String> {
    let mut size = bincode::enc::write::SizeWriter { bytes_written: 0 };
    bincode::serde::encode_into_writer(value, &mut size, bincode::config::standard())
        .map_err(|e| e.to_string())?;
    Ok(size.bytes_written)
}

/// Encodes `value` straight into `out` (no payload in memory: a checkpoint or a snapshot of
/// millions of particles is not held twice while it is written).
fn encode_into<T: Serialize>(value: &T, out: &mut dyn std::io::Write) -> std::io::Result<usize> {
    bincode::serde::encode_into_std_write(value, &mut { out }, bincode::config::standard()).map_err(
        |e| match e {
            bincode::error::EncodeError::Io { inner, .. } => inner,
            other => std::io::Error::other(other.to_string()),
        },
    )
}

/// FNV-1a over the bytes written to it (the fingerprint's encoding, never held).
struct Fnv(u64);

impl bincode::enc::write::Writer for Fnv {
    fn write(&mut self, bytes: &[u8]) -> Result<(), bincode::error::EncodeError> {
        self.0 = fnv1a_from(self.0, bytes);
        Ok(())
    }
}

fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<(T, usize), String> {
    bincode::serde::decode_from_slice(bytes, bincode::config::standard()).map_err(|e| e.to_string())
}

/// The fixed header of a payload of `len` bytes: magic, version, length.
fn header(kind: Kind, len: usize) -> [u8; HEADER_LEN] {
    let mut h = [0u8; HEADER_LEN];
    h[..8].copy_from_slice(&kind.magic);
    h[8..12].copy_from_slice(&kind.version.to_le_bytes());
    h[12..].copy_from_slice(&(len as u64).to_le_bytes());
    h
}

/// Serialises `value` with its header into bytes.
pub fn to_bytes<T: Serialize>(kind: Kind, value: &T) -> Vec<u8> {
    let payload = encode(value).expect("serialising plain data into memory cannot fail");
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
    out.extend_from_slice(&header(kind, payload.len()));
    out.extend_from_slice(&payload);
    out
}

/// Parses bytes written by [`to_bytes`]; `path` is only used in messages.
pub fn from_bytes<T: DeserializeOwned>(
    kind: Kind,
    path: &Path,
    bytes: &[u8],
) -> Result<T, BinError> {
    let p = || path.to_path_buf();
    if bytes.len() < 8 || bytes[..8] != kind.magic {
        let n = bytes.len().min(8);
        return Err(BinError::Magic {
            path: p(),
            what: kind.what,
            found: String::from_utf8_lossy(&bytes[..n]).into_owned(),
            expected: String::from_utf8_lossy(&kind.magic).into_owned(),
        });
    }
    if bytes.len() < HEADER_LEN {
        return Err(BinError::Truncated {
            path: p(),
            what: kind.what,
            expected: 0,
            found: 0,
        });
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().unwrap());
    if version != kind.version {
        return Err(BinError::Version {
            path: p(),
            what: kind.what,
            found: version,
            expected: kind.version,
        });
    }
    let expected = u64::from_le_bytes(bytes[12..20].try_into().unwrap());
    let payload = &bytes[HEADER_LEN..];
    if payload.len() as u64 != expected {
        return Err(BinError::Truncated {
            path: p(),
            what: kind.what,
            expected,
            found: payload.len() as u64,
        });
    }
    let (value, used) = decode::<T>(payload).map_err(|message| BinError::Corrupt {
        path: p(),
        what: kind.what,
        message,
    })?;
    if used != payload.len() {
        return Err(BinError::Corrupt {
            path: p(),
            what: kind.what,
            message: format!("{} trailing bytes after the payload", payload.len() - used),
        });
    }
    Ok(value)
}

/// A 64-bit fingerprint of a value's encoding (FNV-1a): equal values give equal fingerprints
/// on every machine and run, so a checkpoint can tell whether the case or the particles it was
/// made from have changed. Not cryptographic.
pub fn fingerprint<T: Serialize>(value: &T) -> u64 {
    let mut h = Fnv(FNV_OFFSET);
    bincode::serde::encode_into_writer(value, &mut h, bincode::config::standard())
        .expect("serialising plain data into a hash cannot fail");
    h.0
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a, 64 bits.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    fnv1a_from(FNV_OFFSET, bytes)
}

/// FNV-1a from the hash `h` of the bytes before.
fn fnv1a_from(mut h: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Writes `value` to `path` atomically, the header then the payload encoded straight into the
/// file (its length from an encoding pass before: two passes over the value, none held).
pub fn write<T: Serialize>(kind: Kind, path: &Path, value: &T) -> Result<(), BinError> {
    let io = |error| BinError::Io {
        path: path.to_path_buf(),
        error,
    };
    let len = encoded_len(value).map_err(|m| io(std::io::Error::other(m)))?;
    crate::atomic::write_atomic(path, |w| {
        w.write_all(&header(kind, len))?;
        let written = encode_into(value, w)?;
        if written != len {
            return Err(std::io::Error::other(format!(
                "the encoding gave {written} bytes where its sizing pass gave {len}"
            )));
        }
        Ok(())
    })
    .map_err(io)
}

/// Reads a file written by [`write`], refusing another kind, another version or a truncated file.
pub fn read<T: DeserializeOwned>(kind: Kind, path: &Path) -> Result<T, BinError> {
    let bytes = std::fs::read(path).map_err(|error| BinError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    from_bytes(kind, path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    const K: Kind = Kind {
        magic: *b"FLUMETST",
        version: 3,
        what: "test",
    };

    /// `payload` behind a valid header of K.
    fn framed(payload: &[u8]) -> Vec<u8> {
        let mut bytes = Vec::new();
        bytes.extend_from_slice(&K.magic);
        bytes.extend_from_slice(&K.version.to_le_bytes());
        bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        bytes.extend_from_slice(payload);
        bytes
    }

    #[test]
    fn a_payload_claiming_2_to_the_60_elements_is_refused_without_allocating_them() {
        // bincode's varint: 253 then the u64 length; then 16 bytes of data for 2^60 claimed f64s.
        let mut payload = vec![253u8];
        payload.extend_from_slice(&(1u64 << 60).to_le_bytes());
        payload.extend_from_slice(&[0u8; 16]);
        let e = from_bytes::<Vec<f64>>(K, Path::new("x.bin"), &framed(&payload)).unwrap_err();
        assert!(matches!(e, BinError::Corrupt { .. }), "{e}");
        // A particle file's header fields (dimension, dp, h), then 2^60 positions claimed.
        let mut payload = vec![3u8];
        payload.extend_from_slice(&0.01f64.to_le_bytes());
        payload.extend_from_slice(&0.02f64.to_le_bytes());
        payload.push(253);
        payload.extend_from_slice(&(1u64 << 60).to_le_bytes());
        payload.extend_from_slice(&[0u8; 48]);
        let e =
            from_bytes::<crate::particles::ParticleSet>(K, Path::new("p.bin"), &framed(&payload))
                .unwrap_err();
        assert!(matches!(e, BinError::Corrupt { .. }), "{e}");
    }

    #[test]
    fn round_trip_and_refusals() {
        let v: Vec<f64> = (0..100).map(|i| i as f64 * 0.5).collect();
        let bytes = to_bytes(K, &v);
        let p = Path::new("x.bin");
        assert_eq!(from_bytes::<Vec<f64>>(K, p, &bytes).unwrap(), v);

        let short = &bytes[..bytes.len() - 3];
        let e = from_bytes::<Vec<f64>>(K, p, short).unwrap_err();
        assert!(matches!(e, BinError::Truncated { .. }), "{e}");
        assert!(e.to_string().contains("truncated"));

        let mut other = bytes.clone();
        other[8] = 4;
        let e = from_bytes::<Vec<f64>>(K, p, &other).unwrap_err();
        assert!(e.to_string().contains("version 4"), "{e}");

        let mut wrong = bytes.clone();
        wrong[0] = b'X';
        let e = from_bytes::<Vec<f64>>(K, p, &wrong).unwrap_err();
        assert!(
            e.to_string().contains("not recognised as the test file"),
            "{e}"
        );

        let e = from_bytes::<Vec<f64>>(K, p, b"FLU").unwrap_err();
        assert!(matches!(e, BinError::Magic { .. }));
    }

    #[test]
    fn a_file_is_streamed_as_its_bytes_and_hashed_as_its_encoding() {
        // write() encodes straight into the file: the same bytes as to_bytes, which read back.
        let v: Vec<(f64, u32, String)> = (0..1000)
            .map(|i| (i as f64 / 7.0, i * 3, format!("p{i}")))
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("v.bin");
        write(K, &path, &v).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), to_bytes(K, &v));
        assert_eq!(read::<Vec<(f64, u32, String)>>(K, &path).unwrap(), v);
        // fingerprint() hashes the encoding as it is made: the FNV-1a of the payload, so the
        // fingerprints in checkpoints written before it was streamed still match.
        let payload = &to_bytes(K, &v)[HEADER_LEN..];
        assert_eq!(fingerprint(&v), fnv1a(payload));
    }

    #[test]
    fn fingerprints_tell_values_apart() {
        // The FNV-1a test vectors.
        assert_eq!(fnv1a(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a(b"a"), 0xaf63dc4c8601ec8c);
        let a = fingerprint(&vec![1.0f64, 2.0]);
        assert_eq!(a, fingerprint(&vec![1.0f64, 2.0]));
        assert_ne!(a, fingerprint(&vec![1.0f64, 2.0000001]));
        assert_ne!(a, fingerprint(&vec![2.0f64, 1.0]));
    }
}
