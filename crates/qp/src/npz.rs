//! A QP as an `.npz` file in the layout of qpsolvers' `Problem.save` (`P, q, G, h, A, b, lb, ub`),
//! so that qpsolvers and qpbenchmark load it unchanged. Two-sided rows are split as qpbenchmark
//! does: rows with `l == u` go to `A x = b`; every finite side of the others becomes a row of
//! `G x <= h` (`a_i x <= u_i`, then `-a_i x <= -l_i`). An absent field is stored as numpy's
//! `None` (an object array, which `np.load(allow_pickle=False)` refuses with the `ValueError`
//! that qpsolvers' `Problem.load` maps to `None`).

use crate::problem::QpProblem;
use std::io::{Seek, Write};
use zip::write::SimpleFileOptions;
use zip::CompressionMethod;

/// One array of the file: shape and row-major data, or `None`.
enum Array {
    F64(Vec<usize>, Vec<f64>),
    None,
}

fn npy(array: &Array) -> Vec<u8> {
    let (descr, shape, body) = match array {
        Array::F64(shape, data) => {
            let mut body = Vec::with_capacity(data.len() * 8);
            for v in data {
                body.extend_from_slice(&v.to_le_bytes());
            }
            ("<f8", shape.clone(), body)
        }
        // pickle protocol 2 of None: what np.save writes for np.array(None) is a pickled
        // object; a pickled None loads back as None with allow_pickle=True.
        Array::None => ("|O", vec![], vec![0x80, 0x02, b'N', b'.']),
    };
    let shape_text = match shape.len() {
        0 => "()".to_string(),
        1 => format!("({},)", shape[0]),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut header =
        format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_text}, }}");
    // Magic (6) + version (2) + length (2) + header + '\n' is a multiple of 64.
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(&body);
    out
}

/// The qpsolvers arrays of `p`, in `Problem.save`'s order.
fn arrays<const N: usize, const M: usize>(p: &QpProblem<N, M>) -> Vec<(&'static str, Array)> {
    let row = |i: usize, s: f64| (0..N).map(move |j| s * p.a[(i, j)]);
    let (mut g, mut h, mut a, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for i in 0..M {
        if p.l[i] == p.u[i] {
            a.extend(row(i, 1.0));
            b.push(p.l[i]);
        } else {
            if p.u[i].is_finite() {
                g.extend(row(i, 1.0));
                h.push(p.u[i]);
            }
            if p.l[i].is_finite() {
                g.extend(row(i, -1.0));
                h.push(-p.l[i]);
            }
        }
    }
    let matrix = |data: Vec<f64>| {
        if data.is_empty() {
            Array::None
        } else {
            Array::F64(vec![data.len() / N, N], data)
        }
    };
    let vector = |data: Vec<f64>| {
        if data.is_empty() {
            Array::None
        } else {
            Array::F64(vec![data.len()], data)
        }
    };
    let bound = |v: &nalgebra::SVector<f64, N>| {
        if v.iter().all(|x| x.is_infinite()) {
            Array::None
        } else {
            Array::F64(vec![N], v.iter().copied().collect())
        }
    };
    let pm: Vec<f64> = (0..N)
        .flat_map(|i| (0..N).map(move |j| p.p[(i, j)]))
        .collect();
    vec![
        ("P", Array::F64(vec![N, N], pm)),
        ("q", Array::F64(vec![N], p.q.iter().copied().collect())),
        ("G", matrix(g)),
        ("h", vector(h)),
        ("A", matrix(a)),
        ("b", vector(b)),
        ("lb", bound(&p.lb)),
        ("ub", bound(&p.ub)),
    ]
}

/// Write `p` as an `.npz` archive to `out`.
pub fn write_npz<const N: usize, const M: usize, W: Write + Seek>(
    p: &QpProblem<N, M>,
    out: W,
) -> std::io::Result<()> {
    let mut zip = zip::ZipWriter::new(out);
    let opts = SimpleFileOptions::default().compression_method(CompressionMethod::Stored);
    for (name, arr) in arrays(p) {
        zip.start_file(format!("{name}.npy"), opts)
            .map_err(std::io::Error::other)?;
        zip.write_all(&npy(&arr))?;
    }
    zip.finish().map_err(std::io::Error::other)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_header_is_aligned_and_complete() {
        let bytes = npy(&Array::F64(vec![2, 3], vec![1.0; 6]));
        let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        assert_eq!(bytes.len(), 10 + hlen + 48);
        let header = std::str::from_utf8(&bytes[10..10 + hlen]).unwrap();
        assert!(header.contains("'shape': (2, 3)") && header.ends_with('\n'));
    }
}
