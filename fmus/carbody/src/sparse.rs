//! The assembled K and M are dense matrices for the eigen solver, but only ~1 % of their entries are
//! non-zero (beam elements couple neighbouring nodes). Products with many vectors (refinement, generalised
//! matrices, normalisation) go through this compressed-row copy instead of dense n²-per-vector products.
use faer::{Mat, MatRef};

pub struct Csr {
    n: usize,
    row_start: Vec<usize>,
    col: Vec<usize>,
    val: Vec<f64>,
}

impl Csr {
    /// The exact non-zeros of a square dense matrix.
    pub fn from_dense(a: MatRef<'_, f64>) -> Csr {
        let n = a.nrows();
        let (mut row_start, mut col, mut val) = (Vec::with_capacity(n + 1), Vec::new(), Vec::new());
        row_start.push(0);
        for i in 0..n {
            for j in 0..a.ncols() {
                let x = a[(i, j)];
                if x != 0.0 {
                    col.push(j);
                    val.push(x);
                }
            }
            row_start.push(col.len());
        }
        Csr { n, row_start, col, val }
    }

    pub fn nnz(&self) -> usize {
        self.val.len()
    }

    /// A X for a dense X (n × m).
    pub fn mul(&self, x: MatRef<'_, f64>) -> Mat<f64> {
        let m = x.ncols();
        let mut y = Mat::<f64>::zeros(self.n, m);
        for c in 0..m {
            let xc = x.col(c);
            for i in 0..self.n {
                let mut s = 0.0;
                for k in self.row_start[i]..self.row_start[i + 1] {
                    s += self.val[k] * xc[self.col[k]];
                }
                y[(i, c)] = s;
            }
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn equals_the_dense_product() {
        let a = Mat::from_fn(7, 7, |i, j| if (i + 2 * j) % 3 == 0 { (i * 7 + j) as f64 - 20.0 } else { 0.0 });
        let x = Mat::from_fn(7, 3, |i, j| (i as f64).sin() + j as f64);
        let s = Csr::from_dense(a.as_ref());
        assert!(s.nnz() < 49);
        let d = &a * &x;
        assert!((s.mul(x.as_ref()) - d).norm_max() < 1e-12);
    }
}
