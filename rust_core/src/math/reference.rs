//! A slow, accurate `sin`/`cos` for measuring [`super::sincos`]: double-double arithmetic
//! (error-free sums and products), the argument reduced by a four-double π/2 (about 210 bits)
//! with Ogita–Rump–Oishi compensated summation (four passes), then the Taylor series in
//! double-double to `|r|³¹`. About 100 correct bits for `|x| ≤ 2²⁰`; a test and accuracy
//! tool, not for hot loops.

/// `π/2 = P[0] + P[1] + P[2] + P[3] + O(2⁻²¹⁰)` (each the previous residual rounded to
/// nearest).
const P: [f64; 4] = [
    f64::from_bits(0x3FF9_21FB_5444_2D18),
    f64::from_bits(0x3C91_A626_3314_5C07),
    f64::from_bits(0xB91F_1976_B7ED_8FBC),
    f64::from_bits(0x35B4_CF98_E804_177D),
];

/// A double-double `hi + lo` with `|lo| ≤ ulp(hi)/2`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dd {
    /// The leading part.
    pub hi: f64,
    /// The trailing part.
    pub lo: f64,
}

fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

fn fast_two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    Dd {
        hi: s,
        lo: b - (s - a),
    }
}

fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

impl Dd {
    fn add(self, o: Dd) -> Dd {
        let (s, e) = two_sum(self.hi, o.hi);
        let (t, f) = two_sum(self.lo, o.lo);
        let d = fast_two_sum(s, e + t);
        fast_two_sum(d.hi, d.lo + f)
    }
    fn mul(self, o: Dd) -> Dd {
        let (p, e) = two_prod(self.hi, o.hi);
        fast_two_sum(p, e + (self.hi * o.lo + self.lo * o.hi))
    }
    fn div(self, d: f64) -> Dd {
        let q = self.hi / d;
        let (p, e) = two_prod(q, d);
        fast_two_sum(q, (((self.hi - p) - e) + self.lo) / d)
    }
    fn neg(self) -> Dd {
        Dd {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
}

/// `x − k·π/2` as a double-double, `k = round(x·2/π)`, for `|x| ≤ 2²⁰`.
fn reduce(x: f64) -> (Dd, i64) {
    let k = (x * std::f64::consts::FRAC_2_PI).round();
    let mut terms = vec![x];
    for p in P {
        let (h, l) = two_prod(k, p);
        terms.push(-h);
        terms.push(-l);
    }
    // Ogita–Rump–Oishi: each pass of error-free sums moves the value to the last element.
    for _ in 0..4 {
        for i in 1..terms.len() {
            let (s, e) = two_sum(terms[i], terms[i - 1]);
            terms[i] = s;
            terms[i - 1] = e;
        }
    }
    let n = terms.len();
    let lo: f64 = terms[..n - 1].iter().sum();
    (fast_two_sum(terms[n - 1], lo), k as i64)
}

/// `(sin x, cos x)` as double-doubles for `|x| ≤ 2²⁰` (about 100 correct bits).
pub fn sin_cos_dd(x: f64) -> (Dd, Dd) {
    let (r, k) = reduce(x);
    let r2 = r.mul(r);
    let (mut s, mut c) = (r, Dd { hi: 1.0, lo: 0.0 });
    let (mut ts, mut tc) = (r, Dd { hi: 1.0, lo: 0.0 });
    for n in 1..16 {
        let (a, b) = ((2 * n) as f64, (2 * n + 1) as f64);
        ts = ts.mul(r2).div(a * b).neg();
        tc = tc.mul(r2).div((a - 1.0) * a).neg();
        s = s.add(ts);
        c = c.add(tc);
    }
    match k.rem_euclid(4) {
        0 => (s, c),
        1 => (c, s.neg()),
        2 => (s.neg(), c.neg()),
        _ => (c.neg(), s),
    }
}

/// The error of `v` against the double-double `exact`, in ulps of `exact` (the spacing of the
/// doubles in `exact.hi`'s binade; at least the smallest subnormal).
pub fn ulps(v: f64, exact: Dd) -> f64 {
    let e = (v - exact.hi) - exact.lo;
    let binade = f64::from_bits(exact.hi.abs().to_bits() & 0x7FF0_0000_0000_0000);
    let ulp = (binade * f64::EPSILON).max(f64::from_bits(1));
    (e / ulp).abs()
}
