//! Fixed-capacity ring buffer of the last `L` feature frames (the paper's 4 s window, L = 40).

use crate::frame::{FeatureFrame, N_FEATURES};

/// The most recent frames, oldest first on iteration, in storage sized at compile time.
///
/// `CAP` is the capacity; the active length (the model's window) is chosen at construction
/// and may be smaller. Non-finite frames are stored as given; [`Window::frames_since_nonfinite`]
/// tells when such a frame has left the window.
#[derive(Clone, Debug)]
pub struct Window<const CAP: usize> {
    frames: [[f32; N_FEATURES]; CAP],
    /// Active window length, 1..=CAP.
    len: usize,
    /// Number of valid frames stored, 0..=len.
    count: usize,
    /// Slot the next frame is written to, 0..len.
    next: usize,
    /// Pushes since the last non-finite frame was stored (`None` if never).
    since_nonfinite: Option<usize>,
}

impl<const CAP: usize> Window<CAP> {
    /// An empty window of active length `len`; `None` unless `1 <= len <= CAP`.
    pub const fn new(len: usize) -> Option<Self> {
        if len == 0 || len > CAP {
            return None;
        }
        Some(Self {
            frames: [[0.0; N_FEATURES]; CAP],
            len,
            count: 0,
            next: 0,
            since_nonfinite: None,
        })
    }

    /// A window of length `min(len, CAP)` (zero only when `CAP` is zero).
    pub const fn with_len_clamped(len: usize) -> Self {
        let len = if len > CAP { CAP } else { len };
        Self {
            frames: [[0.0; N_FEATURES]; CAP],
            len,
            count: 0,
            next: 0,
            since_nonfinite: None,
        }
    }

    /// Changes the active length in place and empties the window; false (and unchanged)
    /// unless `1 <= len <= CAP`.
    pub fn set_len(&mut self, len: usize) -> bool {
        if len == 0 || len > CAP {
            return false;
        }
        self.len = len;
        self.clear();
        true
    }

    /// Active window length.
    pub const fn len(&self) -> usize {
        self.len
    }

    /// Always false: the active length is at least 1 (see [`Window::count`] for the fill).
    pub const fn is_empty(&self) -> bool {
        false
    }

    /// Frames stored so far, at most [`Window::len`].
    pub const fn count(&self) -> usize {
        self.count
    }

    /// True once `len` frames have been pushed since construction or [`Window::clear`].
    pub const fn is_full(&self) -> bool {
        self.count == self.len
    }

    /// True when every stored frame is finite (a non-finite one has been pushed out).
    pub fn is_clean(&self) -> bool {
        match self.since_nonfinite {
            None => true,
            Some(n) => n >= self.len,
        }
    }

    /// Empties the window (e.g. after a reset of the estimator).
    pub fn clear(&mut self) {
        self.count = 0;
        self.next = 0;
        self.since_nonfinite = None;
    }

    /// Appends a frame, evicting the oldest once full.
    pub fn push(&mut self, frame: &FeatureFrame) {
        let features = frame.to_array();
        if let Some(slot) = self.frames.get_mut(self.next) {
            *slot = features;
        }
        self.next += 1;
        if self.next >= self.len {
            self.next = 0;
        }
        if self.count < self.len {
            self.count += 1;
        }
        self.since_nonfinite = if frame.is_finite() {
            self.since_nonfinite.map(|n| n.saturating_add(1))
        } else {
            Some(0)
        };
    }

    /// Pushes since the most recent non-finite frame (0: the newest frame is non-finite).
    pub const fn frames_since_nonfinite(&self) -> Option<usize> {
        self.since_nonfinite
    }

    /// Stored frames, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &[f32; N_FEATURES]> + Clone {
        let active = self.frames.get(..self.len).unwrap_or(&[]);
        // Not yet full: frames 0..count in order. Full: next..len then 0..next.
        let (older, newer) = if self.count < self.len {
            (active.get(..self.count).unwrap_or(&[]), &[][..])
        } else {
            let (a, b) = active.split_at_checked(self.next).unwrap_or((active, &[]));
            (b, a)
        };
        older.iter().chain(newer.iter())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec::Vec;

    fn frame(v: f32) -> FeatureFrame {
        FeatureFrame::from_array([v; N_FEATURES])
    }

    #[test]
    fn iterates_oldest_first_across_wrap() {
        let mut w = Window::<8>::new(3).unwrap();
        assert!(Window::<8>::new(9).is_none() && Window::<8>::new(0).is_none());
        for i in 0..2 {
            w.push(&frame(i as f32));
        }
        assert!(!w.is_full());
        let got: Vec<f32> = w.iter().map(|f| f[0]).collect();
        assert_eq!(got, [0.0, 1.0]);
        for i in 2..7 {
            w.push(&frame(i as f32));
        }
        assert!(w.is_full());
        let got: Vec<f32> = w.iter().map(|f| f[0]).collect();
        assert_eq!(got, [4.0, 5.0, 6.0]);
    }

    #[test]
    fn nonfinite_frame_leaves_after_one_window() {
        let mut w = Window::<4>::new(4).unwrap();
        for _ in 0..4 {
            w.push(&frame(1.0));
        }
        assert!(w.is_clean());
        w.push(&frame(f32::NAN));
        for _ in 0..3 {
            assert!(!w.is_clean());
            w.push(&frame(1.0));
        }
        assert!(!w.is_clean());
        w.push(&frame(1.0));
        assert!(w.is_clean());
        assert!(w.iter().all(|f| f[0] == 1.0));
    }
}
