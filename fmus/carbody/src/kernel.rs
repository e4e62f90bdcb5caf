//! Dense kernels of the car body's step: the modal projection of the contact forces, and the output
//! recovery (rows of shapes or stress coefficients times the modal state).
//!
//! Layout: every modal vector and every matrix row is padded with zeros to whole [`Lane`]s of [`W`] values,
//! 64-byte aligned, rows contiguous. Each kernel keeps [`W`] independent partial sums per output (one per
//! lane), so the accumulation order is fixed by this source, not by the vector width: the AVX build of the
//! step ([`crate::dynamics::Body::step`] picks it at run time) gives bit for bit the results of the portable
//! build that any x86-64 (or other target) runs. No FMA for the same reason (a fused multiply–add rounds once
//! where the portable build rounds twice). Explicit intrinsics rather than auto-vectorised loops: LLVM's SLP
//! vectoriser chose to vectorise the 4-row block across rows (shuffles on every load), which costs far more
//! instructions per step (counts: docs/carbody.md, "Speed").

/// Values per lane: one AVX-512 register, two AVX2, four SSE2.
pub const W: usize = 8;

/// `W` consecutive values of a padded vector or row.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
pub struct Lane(pub [f64; W]);

/// Lanes needed for `n` values.
pub fn lanes(n: usize) -> usize {
    n.div_ceil(W)
}

/// `x` zero-padded to `chunks` lanes (values beyond `chunks · W` are an error of the caller and dropped).
pub fn to_lanes(x: &[f64], chunks: usize) -> Vec<Lane> {
    let mut v = vec![Lane::default(); chunks];
    for (i, &xi) in x.iter().take(chunks * W).enumerate() {
        v[i / W].0[i % W] = xi;
    }
    v
}

/// The values of a lane slice.
pub fn flat(v: &[Lane]) -> &[f64] {
    // SAFETY: Lane is repr(C) around [f64; W]; its size is exactly W · 8 = 64 bytes (= its alignment), so a
    // slice of k lanes is k · W contiguous, initialised, properly aligned f64 with the slice's lifetime.
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<f64>(), v.len() * W) }
}

/// Mutable values of a lane slice.
pub fn flat_mut(v: &mut [Lane]) -> &mut [f64] {
    // SAFETY: as in `flat`; the exclusive borrow of `v` is carried over to the result.
    unsafe { std::slice::from_raw_parts_mut(v.as_mut_ptr().cast::<f64>(), v.len() * W) }
}

/// A row-major matrix whose rows are `chunks` lanes each (zero-padded), stored contiguously.
#[derive(Clone, Debug, PartialEq)]
pub struct Rows {
    rows: usize,
    chunks: usize,
    data: Vec<Lane>,
}

impl Rows {
    /// Rows of at most `chunks · W` values each.
    pub fn new<'a>(chunks: usize, rows: impl IntoIterator<Item = &'a [f64]>) -> Rows {
        let mut data = Vec::new();
        let mut n = 0;
        for r in rows {
            data.extend(to_lanes(r, chunks));
            n += 1;
        }
        Rows { rows: n, chunks, data }
    }
    pub fn rows(&self) -> usize {
        self.rows
    }
    pub fn row(&self, r: usize) -> &[Lane] {
        &self.data[r * self.chunks..(r + 1) * self.chunks]
    }
}

/// One lane's arithmetic. Two implementations: [`Portable`] (plain f64, any target) and, on x86-64, `Avx`
/// (two 256-bit registers). Both do lane-wise IEEE multiplies and adds in the same order and sum a lane in
/// the same tree, so they give identical bits.
pub trait Simd: Copy {
    /// # Safety
    /// The implementation's CPU features must be present.
    unsafe fn load(l: &Lane) -> Self;
    /// # Safety
    /// As for `load`.
    unsafe fn splat(x: f64) -> Self;
    /// # Safety
    /// As for `load`.
    unsafe fn add(self, b: Self) -> Self;
    /// # Safety
    /// As for `load`.
    unsafe fn sub(self, b: Self) -> Self;
    /// # Safety
    /// As for `load`.
    unsafe fn mul(self, b: Self) -> Self;
    /// # Safety
    /// As for `load`.
    unsafe fn store(self, l: &mut Lane);
    /// ((a0 + a4) + (a2 + a6)) + ((a1 + a5) + (a3 + a7)).
    /// # Safety
    /// As for `load`.
    unsafe fn hsum(self) -> f64;
}

/// Plain f64 lanes (what the compiler makes of them for the baseline target).
#[derive(Clone, Copy)]
pub struct Portable([f64; W]);

impl Simd for Portable {
    #[inline(always)]
    unsafe fn load(l: &Lane) -> Self {
        Portable(l.0)
    }
    #[inline(always)]
    unsafe fn splat(x: f64) -> Self {
        Portable([x; W])
    }
    #[inline(always)]
    unsafe fn add(self, b: Self) -> Self {
        Portable(std::array::from_fn(|l| self.0[l] + b.0[l]))
    }
    #[inline(always)]
    unsafe fn sub(self, b: Self) -> Self {
        Portable(std::array::from_fn(|l| self.0[l] - b.0[l]))
    }
    #[inline(always)]
    unsafe fn mul(self, b: Self) -> Self {
        Portable(std::array::from_fn(|l| self.0[l] * b.0[l]))
    }
    #[inline(always)]
    unsafe fn store(self, l: &mut Lane) {
        l.0 = self.0;
    }
    #[inline(always)]
    unsafe fn hsum(self) -> f64 {
        let a = self.0;
        ((a[0] + a[4]) + (a[2] + a[6])) + ((a[1] + a[5]) + (a[3] + a[7]))
    }
}

#[cfg(target_arch = "x86_64")]
pub use avx::Avx;

#[cfg(target_arch = "x86_64")]
mod avx {
    use super::{Lane, Simd};
    use std::arch::x86_64::*;

    /// Lanes 0–3 and 4–7 in two AVX registers (no FMA: see the module comment).
    #[derive(Clone, Copy)]
    pub struct Avx(__m256d, __m256d);

    impl Simd for Avx {
        #[inline]
        #[target_feature(enable = "avx")]
        unsafe fn load(l: &Lane) -> Self {
            // Lanes are 64-byte aligned.
            Avx(_mm256_load_pd(l.0.as_ptr()), _mm256_load_pd(l.0.as_ptr().add(4)))
        }
        #[inline]
        #[target_feature(enable = "avx")]
        unsafe fn splat(x: f64) -> Self {
            Avx(_mm256_set1_pd(x), _mm256_set1_pd(x))
        }
        #[inline]
        #[target_feature(enable = "avx")]
        unsafe fn add(self, b: Self) -> Self {
            Avx(_mm256_add_pd(self.0, b.0), _mm256_add_pd(self.1, b.1))
        }
        #[inline]
        #[target_feature(enable = "avx")]
        unsafe fn sub(self, b: Self) -> Self {
            Avx(_mm256_sub_pd(self.0, b.0), _mm256_sub_pd(self.1, b.1))
        }
        #[inline]
        #[target_feature(enable = "avx")]
        unsafe fn mul(self, b: Self) -> Self {
            Avx(_mm256_mul_pd(self.0, b.0), _mm256_mul_pd(self.1, b.1))
        }
        #[inline]
        #[target_feature(enable = "avx")]
        unsafe fn store(self, l: &mut Lane) {
            _mm256_store_pd(l.0.as_mut_ptr(), self.0);
            _mm256_store_pd(l.0.as_mut_ptr().add(4), self.1);
        }
        #[inline]
        #[target_feature(enable = "avx")]
        unsafe fn hsum(self) -> f64 {
            // [a0+a4, a1+a5, a2+a6, a3+a7] → [(a0+a4)+(a2+a6), (a1+a5)+(a3+a7)] → their sum.
            let s = _mm256_add_pd(self.0, self.1);
            let t = _mm_add_pd(_mm256_castpd256_pd128(s), _mm256_extractf128_pd(s, 1));
            _mm_cvtsd_f64(_mm_add_sd(t, _mm_unpackhi_pd(t, t)))
        }
    }
}

/// `y[r] = row_r · x` for every row. Four rows share each load of `x`.
///
/// # Safety
/// `S`'s CPU features must be present.
#[inline(always)]
pub unsafe fn matvec<S: Simd>(a: &Rows, x: &[Lane], y: &mut [f64]) {
    let x = &x[..a.chunks];
    let y = &mut y[..a.rows];
    let mut r = 0;
    while r + 4 <= a.rows {
        let (r0, r1, r2, r3) = (a.row(r), a.row(r + 1), a.row(r + 2), a.row(r + 3));
        let z = S::splat(0.0);
        let mut acc = [z; 4];
        for ((((xc, a0), a1), a2), a3) in x.iter().zip(r0).zip(r1).zip(r2).zip(r3) {
            let xv = S::load(xc);
            acc[0] = acc[0].add(S::load(a0).mul(xv));
            acc[1] = acc[1].add(S::load(a1).mul(xv));
            acc[2] = acc[2].add(S::load(a2).mul(xv));
            acc[3] = acc[3].add(S::load(a3).mul(xv));
        }
        for (k, s) in acc.iter().enumerate() {
            y[r + k] = s.hsum();
        }
        r += 4;
    }
    while r < a.rows {
        let mut acc = S::splat(0.0);
        for (xc, a0) in x.iter().zip(a.row(r)) {
            acc = acc.add(S::load(a0).mul(S::load(xc)));
        }
        y[r] = acc.hsum();
        r += 1;
    }
}

/// `y[r] = row_r · x` and `z[r] = row_r · v` in one pass over the rows (displacements and velocities share
/// their shape rows). Two rows at a time: four accumulators stay in registers.
///
/// # Safety
/// `S`'s CPU features must be present.
#[inline(always)]
pub unsafe fn matvec2<S: Simd>(a: &Rows, x: &[Lane], v: &[Lane], y: &mut [f64], z: &mut [f64]) {
    let (x, v) = (&x[..a.chunks], &v[..a.chunks]);
    let (y, z) = (&mut y[..a.rows], &mut z[..a.rows]);
    let mut r = 0;
    while r + 2 <= a.rows {
        let (r0, r1) = (a.row(r), a.row(r + 1));
        let zero = S::splat(0.0);
        let mut acc = [zero; 4];
        for (((xc, vc), a0), a1) in x.iter().zip(v).zip(r0).zip(r1) {
            let (xv, vv, a0, a1) = (S::load(xc), S::load(vc), S::load(a0), S::load(a1));
            acc[0] = acc[0].add(a0.mul(xv));
            acc[1] = acc[1].add(a1.mul(xv));
            acc[2] = acc[2].add(a0.mul(vv));
            acc[3] = acc[3].add(a1.mul(vv));
        }
        y[r] = acc[0].hsum();
        y[r + 1] = acc[1].hsum();
        z[r] = acc[2].hsum();
        z[r + 1] = acc[3].hsum();
        r += 2;
    }
    if r < a.rows {
        let zero = S::splat(0.0);
        let mut acc = [zero; 2];
        for ((xc, vc), a0) in x.iter().zip(v).zip(a.row(r)) {
            let a0 = S::load(a0);
            acc[0] = acc[0].add(a0.mul(S::load(xc)));
            acc[1] = acc[1].add(a0.mul(S::load(vc)));
        }
        y[r] = acc[0].hsum();
        z[r] = acc[1].hsum();
    }
}

/// `out = base + Σ_k u[k] · row_k` over the first `u.len()` rows (the transpose product: contact forces to
/// modal forces). Lane by lane, so each lane's sum stays in a register while the rows stream past; the
/// terms are added in input order, k = 0 first.
///
/// # Safety
/// `S`'s CPU features must be present.
#[inline(always)]
pub unsafe fn project<S: Simd>(a: &Rows, u: &[f64], base: &[Lane], out: &mut [Lane]) {
    let k = u.len().min(a.rows);
    let (u, data) = (&u[..k], &a.data[..k * a.chunks]);
    for (c, (o, b)) in out[..a.chunks].iter_mut().zip(&base[..a.chunks]).enumerate() {
        let mut acc = S::load(b);
        for (&uk, g) in u.iter().zip(data[c..].iter().step_by(a.chunks)) {
            acc = acc.add(S::splat(uk).mul(S::load(g)));
        }
        acc.store(o);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive_dot(a: &[f64], x: &[f64]) -> f64 {
        a.iter().zip(x).map(|(a, b)| a * b).sum()
    }

    #[test]
    fn kernels_equal_plain_sums_for_every_shape() {
        for n in [1usize, 7, 8, 9, 31, 198] {
            let chunks = lanes(n);
            for rows in [1usize, 2, 3, 4, 5, 21] {
                let m: Vec<Vec<f64>> =
                    (0..rows).map(|r| (0..n).map(|j| ((r * 31 + j * 7) as f64 * 0.37).sin()).collect()).collect();
                let a = Rows::new(chunks, m.iter().map(|r| r.as_slice()));
                let x: Vec<f64> = (0..n).map(|j| (j as f64 * 0.11).cos()).collect();
                let v: Vec<f64> = (0..n).map(|j| 1.0 + j as f64).collect();
                let (xl, vl) = (to_lanes(&x, chunks), to_lanes(&v, chunks));
                let (mut y, mut z, mut y1) = (vec![0.0; rows], vec![0.0; rows], vec![0.0; rows]);
                // SAFETY: Portable needs nothing.
                unsafe {
                    matvec2::<Portable>(&a, &xl, &vl, &mut y, &mut z);
                    matvec::<Portable>(&a, &xl, &mut y1);
                }
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx") {
                    let (mut ya, mut za, mut y1a) = (vec![0.0; rows], vec![0.0; rows], vec![0.0; rows]);
                    // SAFETY: AVX detected.
                    unsafe {
                        matvec2::<Avx>(&a, &xl, &vl, &mut ya, &mut za);
                        matvec::<Avx>(&a, &xl, &mut y1a);
                    }
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(
                        (bits(&ya), bits(&za), bits(&y1a)),
                        (bits(&y), bits(&z), bits(&y1)),
                        "AVX and portable kernels differ"
                    );
                }
                for r in 0..rows {
                    let (ey, ez) = (naive_dot(&m[r], &x), naive_dot(&m[r], &v));
                    assert!((y[r] - ey).abs() <= 1e-13 * (1.0 + ey.abs()), "n {n} rows {rows} r {r}: {} vs {ey}", y[r]);
                    assert!((z[r] - ez).abs() <= 1e-13 * (1.0 + ez.abs()));
                    // Same per-row accumulation order in both kernels and in every row block.
                    assert_eq!(y[r].to_bits(), y1[r].to_bits());
                }
                let u: Vec<f64> = (0..rows).map(|k| k as f64 - 1.5).collect();
                let base = to_lanes(&x, chunks);
                let mut out = vec![Lane::default(); chunks];
                // SAFETY: Portable needs nothing.
                unsafe { project::<Portable>(&a, &u, &base, &mut out) };
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx") {
                    let mut out_avx = vec![Lane::default(); chunks];
                    // SAFETY: AVX detected.
                    unsafe { project::<Avx>(&a, &u, &base, &mut out_avx) };
                    assert_eq!(out_avx, out, "AVX and portable projection differ");
                }
                for j in 0..n {
                    let mut e = x[j];
                    for k in 0..rows {
                        e += u[k] * m[k][j];
                    }
                    assert_eq!(flat(&out)[j].to_bits(), e.to_bits(), "project: same order as the plain loop");
                }
                assert!(flat(&out)[n..].iter().all(|&p| p == 0.0), "padding stays zero");
            }
        }
    }

    #[test]
    fn lanes_are_aligned_and_flat_views_cover_them() {
        let v = to_lanes(&[1.0, 2.0, 3.0], 2);
        assert_eq!(v.as_ptr() as usize % 64, 0);
        assert_eq!(flat(&v), &[1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    }
}
