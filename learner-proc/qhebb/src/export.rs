//! A model for other tools: the linkage matrix as a NumPy `.npy` file and
//! the parameters that give its rows and columns their meaning as JSON
//! (`learner-proc export --npy DIR`, docs/learning-impl.md "Export").

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::model::{ModelCounters, QHebbModel};
use crate::params::ModelParams;

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("cannot write {path}: {source}")]
    Write { path: PathBuf, source: std::io::Error },
}

/// `coding.json`: what the matrix's axes mean.
#[derive(Debug, Serialize)]
struct Coding<'a> {
    /// Shape of `linkage.npy`: `[k_out, features * k_in]`.
    shape: [usize; 2],
    /// Column `f * k_in + c` is input channel `c` of feature `f`; row `k` is
    /// steering channel `k` over `steer_range`.
    layout: &'static str,
    params: &'a ModelParams,
    frames_seen: u64,
    frames_trained: u64,
    frames_rejected: u64,
}

/// The bytes of a version 1.0 `.npy` file holding `data` as little-endian
/// f64 in C order with `shape`.
pub fn npy_f64(shape: &[usize], data: &[f64]) -> Vec<u8> {
    debug_assert_eq!(shape.iter().product::<usize>(), data.len());
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape = if dims.len() == 1 { format!("({},)", dims[0]) } else { format!("({})", dims.join(", ")) };
    let mut header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {shape}, }}");
    // Magic (6) + version (2) + header length (2) + header + '\n', padded to 64 bytes.
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + 8 * data.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// Writes `dir/linkage.npy` (the matrix `C`, K_out x inputs) and
/// `dir/coding.json`; creates `dir`. Returns the two paths.
pub fn export_npy(model: &QHebbModel, dir: &Path) -> Result<[PathBuf; 2], ExportError> {
    let write = |path: PathBuf, bytes: &[u8]| -> Result<PathBuf, ExportError> {
        std::fs::create_dir_all(dir)
            .and_then(|()| std::fs::File::create(&path))
            .and_then(|mut f| f.write_all(bytes))
            .map_err(|source| ExportError::Write { path: path.clone(), source })?;
        Ok(path)
    };
    let p = model.params();
    let shape = [p.k_out, p.inputs()];
    let ModelCounters { frames_seen, frames_trained, frames_rejected } = model.counters();
    let coding = Coding {
        shape,
        layout: "rows: steering channels over steer_range; column f * k_in + c: channel c of GIST feature f",
        params: p,
        frames_seen,
        frames_trained,
        frames_rejected,
    };
    let json = serde_json::to_string_pretty(&coding).expect("plain data serialises");
    Ok([write(dir.join("linkage.npy"), &npy_f64(&shape, &model.to_dense()))?, write(dir.join("coding.json"), json.as_bytes())?])
}

#[cfg(test)]
mod tests {
    use super::npy_f64;

    #[test]
    fn npy_header_is_aligned_and_describes_the_data() {
        let bytes = npy_f64(&[2, 3], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
        let len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + len) % 64, 0);
        let header = std::str::from_utf8(&bytes[10..10 + len]).unwrap();
        assert!(header.starts_with("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }"), "{header}");
        assert!(header.ends_with('\n'));
        assert_eq!(bytes.len(), 10 + len + 48);
        assert_eq!(f64::from_le_bytes(bytes[10 + len + 40..].try_into().unwrap()), 6.0);
    }
}
