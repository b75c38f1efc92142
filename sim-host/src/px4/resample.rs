//! Time series of one topic and their 10 Hz resampling: linear, nlerp, sample-and-hold.

/// Longest gap between two logged samples that interpolation bridges, s.
pub const MAX_BRIDGE_S: f64 = 0.5;

/// Samples of some fields of one topic, time strictly increasing (s since boot).
#[derive(Clone, Debug, Default)]
pub struct TopicSeries {
    pub t: Vec<f64>,
    pub v: Vec<Vec<f64>>,
}

impl TopicSeries {
    /// Appends a sample; one not later than the last is dropped.
    pub fn push(&mut self, t: f64, v: Vec<f64>) {
        if self.t.last().is_none_or(|&last| t > last) {
            self.t.push(t);
            self.v.push(v);
        }
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    pub fn first_t(&self) -> f64 {
        self.t.first().copied().unwrap_or(f64::INFINITY)
    }

    pub fn last_t(&self) -> f64 {
        self.t.last().copied().unwrap_or(f64::NEG_INFINITY)
    }

    /// Appends to every sample the time derivative of its fields `fields`: centred between
    /// the neighbouring samples, one-sided at an end or beside a gap over [`MAX_BRIDGE_S`]
    /// (an isolated sample gets NaN, which the import leaves out as a dropout would be).
    pub fn append_derivative(&mut self, fields: std::ops::Range<usize>) {
        let n = self.t.len();
        let near = |i: usize, j: usize| (self.t[j] - self.t[i]).abs() <= MAX_BRIDGE_S;
        let rates: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                let lo = if i > 0 && near(i - 1, i) { i - 1 } else { i };
                let hi = if i + 1 < n && near(i, i + 1) {
                    i + 1
                } else {
                    i
                };
                let dt = self.t[hi] - self.t[lo];
                fields
                    .clone()
                    .map(|k| match hi > lo {
                        true => (self.v[hi][k] - self.v[lo][k]) / dt,
                        false => f64::NAN,
                    })
                    .collect()
            })
            .collect();
        for (v, r) in self.v.iter_mut().zip(rates) {
            v.extend(r);
        }
    }

    /// The samples around `t` and the weight of the later one, if they are at most
    /// [`MAX_BRIDGE_S`] apart.
    fn bracket(&self, t: f64) -> Option<(usize, usize, f64)> {
        let j = self.t.partition_point(|&x| x < t);
        if self.t.get(j) == Some(&t) {
            return Some((j, j, 0.0));
        }
        let (t0, t1) = (*self.t.get(j.checked_sub(1)?)?, *self.t.get(j)?);
        (t1 - t0 <= MAX_BRIDGE_S).then(|| (j - 1, j, (t - t0) / (t1 - t0)))
    }

    /// Linear interpolation of every field at `t`.
    pub fn linear(&self, t: f64) -> Option<Vec<f64>> {
        let (i, j, w) = self.bracket(t)?;
        let (a, b) = (&self.v[i], &self.v[j]);
        Some(a.iter().zip(b).map(|(x, y)| x + w * (y - x)).collect())
    }

    /// Normalised linear interpolation of a quaternion series (fields w, x, y, z).
    pub fn nlerp(&self, t: f64) -> Option<[f64; 4]> {
        let (i, j, w) = self.bracket(t)?;
        let (a, b) = (&self.v[i], &self.v[j]);
        let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
        let s = if dot < 0.0 { -1.0 } else { 1.0 };
        let q: [f64; 4] = std::array::from_fn(|k| a[k] + w * (s * b[k] - a[k]));
        let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        (norm > 0.0).then(|| q.map(|x| x / norm))
    }

    /// The last sample at or before `t`.
    pub fn hold(&self, t: f64) -> Option<&[f64]> {
        let j = self.t.partition_point(|&x| x <= t);
        self.v.get(j.checked_sub(1)?).map(Vec::as_slice)
    }
}
