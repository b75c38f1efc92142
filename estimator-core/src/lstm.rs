//! Bi-LSTM + head inference with burn 0.22 semantics, into caller scratch, allocation-free.
//!
//! Per direction and step (burn-nn `Lstm::forward_iter`), with gates stacked in the order
//! input, forget, output, cell:
//! `g = (W_ih x_t + b_ih) + (W_hh h + b_hh)`, `i, f, o = sigmoid(g_i, g_f, g_o)`,
//! `c = f * c + i * tanh(g_c)`, `h = o * tanh(c)`, from zero initial states. A bidirectional
//! layer's output at step t is `[h_fwd(t), h_rev(t)]` (burn concatenates forward then reverse);
//! the reverse pass runs from the last frame to the first. The head reads the top layer's
//! output at the last step, so the top reverse pass is a single step from zero state.

use crate::activation::{Activation, ActivationFns, FastAct, LibmAct};
use crate::arch::Arch;
use crate::cell;
use crate::error::InferError;
use crate::frame::{FeatureFrame, WindNed};
use crate::meta::{FeatureSet, ModelMeta};
use crate::norm::{N_OUTPUTS, NormStats};
use crate::weights::{WeightSlice, affine, affine_add};

/// A validated model: architecture, normalisation and tensors (borrowed or copied).
///
/// Built by [`crate::Blob::model`] or [`crate::Blob::copy_into`]; running it never panics.
#[derive(Clone, Copy, Debug)]
pub struct BiLstmModel<W: WeightSlice> {
    arch: Arch,
    meta: ModelMeta,
    norm: NormStats,
    tensors: W,
    activation: Activation,
}

/// One LSTM direction's four tensors.
#[derive(Clone, Copy)]
struct DirectionWeights<W> {
    w_ih: W,
    b_ih: W,
    w_hh: W,
    b_hh: W,
}

/// Splits successive tensors off the tensor section.
struct Cursor<W>(W);

impl<W: WeightSlice> Cursor<W> {
    fn take(&mut self, n: usize) -> Result<W, InferError> {
        let (a, b) = self.0.split_at(n).ok_or(InferError::WeightsShort)?;
        self.0 = b;
        Ok(a)
    }

    fn direction(&mut self, arch: &Arch, layer: usize) -> Result<DirectionWeights<W>, InferError> {
        let g = 4 * arch.hidden as usize;
        Ok(DirectionWeights {
            w_ih: self.take(g * arch.layer_inputs(layer))?,
            b_ih: self.take(g)?,
            w_hh: self.take(g * arch.hidden as usize)?,
            b_hh: self.take(g)?,
        })
    }
}

/// Recurrent state buffers of one direction, borrowed from scratch.
struct State<'s> {
    gates: &'s mut [f32],
    h_prev: &'s mut [f32],
    h_new: &'s mut [f32],
    c: &'s mut [f32],
}

fn take_mut<'s>(buf: &mut &'s mut [f32], n: usize) -> Result<&'s mut [f32], InferError> {
    let whole = core::mem::take(buf);
    let got = whole.len();
    let (a, b) = whole
        .split_at_mut_checked(n)
        .ok_or(InferError::ScratchTooSmall { needed: n, got })?;
    *buf = b;
    Ok(a)
}

impl<W: WeightSlice> BiLstmModel<W> {
    /// Assembles a model from parts already validated by the blob parser.
    pub(crate) fn from_validated(arch: Arch, meta: ModelMeta, norm: NormStats, tensors: W) -> Self {
        Self {
            arch,
            meta,
            norm,
            tensors,
            activation: Activation::default(),
        }
    }

    /// The architecture.
    pub fn arch(&self) -> &Arch {
        &self.arch
    }

    /// What the model means: features, target, label, training envelope.
    pub fn meta(&self) -> &ModelMeta {
        &self.meta
    }

    /// The normalisation statistics.
    pub fn norm(&self) -> &NormStats {
        &self.norm
    }

    /// The activation implementation in use.
    pub fn activation(&self) -> Activation {
        self.activation
    }

    /// Selects the activation implementation ([`Activation::Fast`] by default).
    pub fn with_activation(mut self, activation: Activation) -> Self {
        self.activation = activation;
        self
    }

    /// f32 scratch [`BiLstmModel::infer`] needs.
    pub fn scratch_len(&self) -> usize {
        self.arch.scratch_len()
    }

    /// Estimates the wind (m/s, NED) from exactly `window` raw frames, oldest first, for a
    /// model of the paper's 11 features predicting the wind. A model that takes the physics
    /// features gives [`InferError::NeedsPhysicsFeatures`]: use [`BiLstmModel::infer_rows`]
    /// or the estimator, which computes them.
    pub fn infer<'f, I>(&self, frames: I, scratch: &mut [f32]) -> Result<WindNed, InferError>
    where
        I: IntoIterator<Item = &'f FeatureFrame>,
    {
        if self.meta.features != FeatureSet::Paper {
            return Err(InferError::NeedsPhysicsFeatures);
        }
        self.infer_rows(frames.into_iter().map(FeatureFrame::to_array), scratch)
    }

    /// The denormalised network output from exactly `window` raw input rows (each at least
    /// `arch.inputs` values in model order), oldest first: the wind for [`crate::Target::Wind`],
    /// the correction to the smoothed physics estimate for a residual model.
    pub fn infer_rows<I>(&self, rows: I, scratch: &mut [f32]) -> Result<WindNed, InferError>
    where
        I: IntoIterator,
        I::Item: AsRef<[f32]>,
    {
        let y = self.forward_normalised(rows, scratch)?;
        Ok(self.norm.denormalise(y))
    }

    /// The network's normalised output (before inverse normalisation), as burn returns it.
    pub fn forward_normalised<I>(
        &self,
        frames: I,
        scratch: &mut [f32],
    ) -> Result<[f32; N_OUTPUTS], InferError>
    where
        I: IntoIterator,
        I::Item: AsRef<[f32]>,
    {
        match self.activation {
            Activation::Fast => self.forward_with::<FastAct, I>(frames, scratch),
            Activation::Libm => self.forward_with::<LibmAct, I>(frames, scratch),
        }
    }

    fn forward_with<A: ActivationFns, I>(
        &self,
        frames: I,
        scratch: &mut [f32],
    ) -> Result<[f32; N_OUTPUTS], InferError>
    where
        I: IntoIterator,
        I::Item: AsRef<[f32]>,
    {
        let arch = &self.arch;
        let (h, len, n_in) = (
            arch.hidden as usize,
            arch.window as usize,
            arch.inputs as usize,
        );
        let needed = arch.scratch_len();
        if scratch.len() < needed {
            return Err(InferError::ScratchTooSmall {
                needed,
                got: scratch.len(),
            });
        }
        let layers = arch.layers as usize;
        let seq = len * 2 * h;
        let mut rest = scratch;
        let x = take_mut(&mut rest, len * n_in)?;
        let seq_a = take_mut(&mut rest, if layers >= 2 { seq } else { 0 })?;
        let seq_b = take_mut(&mut rest, if layers >= 3 { seq } else { 0 })?;
        let mut state = State {
            gates: take_mut(&mut rest, 4 * h)?,
            h_prev: take_mut(&mut rest, h)?,
            h_new: take_mut(&mut rest, h)?,
            c: take_mut(&mut rest, h)?,
        };
        let head_in = take_mut(&mut rest, 2 * h)?;
        let head_hidden = take_mut(&mut rest, arch.head_hidden as usize)?;

        let mut got = 0;
        let mut rows = x.chunks_exact_mut(n_in);
        for frame in frames {
            got += 1;
            let frame = frame.as_ref();
            if frame.len() < n_in {
                return Err(InferError::RowTooShort {
                    needed: n_in,
                    got: frame.len(),
                });
            }
            if let Some(row) = rows.next() {
                self.norm.normalise_into(frame, row);
            }
        }
        if got != len {
            return Err(InferError::WindowLength { expected: len, got });
        }

        let mut cursor = Cursor(self.tensors);
        for layer in 0..layers {
            let fwd = cursor.direction(arch, layer)?;
            let rev = cursor.direction(arch, layer)?;
            let width = if layer == 0 { n_in } else { 2 * h };
            // Ping-pong: layer 0 reads `x`, odd layers read `seq_a`, even layers above 0 `seq_b`;
            // every layer below the top writes the other buffer.
            let (input, out): (&[f32], &mut [f32]) = match layer {
                0 => (x, seq_a),
                l if l % 2 == 1 => (seq_a, seq_b),
                _ => (seq_b, seq_a),
            };
            if layer + 1 < layers {
                run_direction::<A, W>(
                    &fwd,
                    input,
                    width,
                    len,
                    false,
                    len,
                    Some((&mut *out, 0)),
                    &mut state,
                );
                run_direction::<A, W>(
                    &rev,
                    input,
                    width,
                    len,
                    true,
                    len,
                    Some((out, h)),
                    &mut state,
                );
            } else {
                run_direction::<A, W>(&fwd, input, width, len, false, len, None, &mut state);
                copy_into(head_in, 0, state.h_prev);
                run_direction::<A, W>(&rev, input, width, len, true, 1, None, &mut state);
                copy_into(head_in, h, state.h_prev);
            }
        }

        let w1 = cursor.take(arch.head_hidden as usize * 2 * h)?;
        let b1 = cursor.take(arch.head_hidden as usize)?;
        let w2 = cursor.take(N_OUTPUTS * arch.head_hidden as usize)?;
        let b2 = cursor.take(N_OUTPUTS)?;
        affine(w1, b1, head_in, head_hidden);
        for v in head_hidden.iter_mut() {
            // ReLU that keeps NaN visible to the output check.
            if *v < 0.0 {
                *v = 0.0;
            }
        }
        let mut y = [0.0f32; N_OUTPUTS];
        affine(w2, b2, head_hidden, &mut y);
        Ok(y)
    }
}

fn copy_into(dst: &mut [f32], offset: usize, src: &[f32]) {
    for (d, s) in dst.iter_mut().skip(offset).zip(src) {
        *d = *s;
    }
}

/// Runs `steps` steps of one direction over `input` (`len` rows of `width`), from zero state.
/// Forward visits rows 0, 1, ...; reverse visits len-1, len-2, .... Each step's hidden state
/// goes to `out` row t at column `offset` (row width 2h) when given; the last hidden state is
/// left in `state.h_prev`.
#[allow(clippy::too_many_arguments)]
fn run_direction<A: ActivationFns, W: WeightSlice>(
    wts: &DirectionWeights<W>,
    input: &[f32],
    width: usize,
    len: usize,
    reverse: bool,
    steps: usize,
    mut out: Option<(&mut [f32], usize)>,
    state: &mut State<'_>,
) {
    let h = state.c.len();
    state.c.fill(0.0);
    state.h_prev.fill(0.0);
    for s in 0..steps.min(len) {
        let t = if reverse { len - 1 - s } else { s };
        let x_t = input.get(t * width..(t + 1) * width).unwrap_or(&[]);
        affine(wts.w_ih, wts.b_ih, x_t, state.gates);
        if s == 0 {
            // Zero state: W_hh h is exactly zero, only the bias remains.
            for (g, b) in state.gates.iter_mut().zip(wts.b_hh.values()) {
                *g += b;
            }
        } else {
            affine_add(wts.w_hh, wts.b_hh, state.h_prev, state.gates);
        }
        cell::update::<A>(state.gates, state.c, state.h_new);
        core::mem::swap(&mut state.h_prev, &mut state.h_new);
        if let Some((buf, offset)) = out.as_mut() {
            let row = buf.get_mut(t * 2 * h..(t + 1) * 2 * h).unwrap_or(&mut []);
            copy_into(row, *offset, state.h_prev);
        }
    }
}
