//! Shape of a Bi-LSTM wind model: sizes, the documented tensor order, and derived counts.

use crate::error::{BlobError, Field};
use crate::frame::N_FEATURES;
use crate::meta::MAX_INPUTS;
use crate::norm::N_OUTPUTS;

/// Architecture declared by a weight blob: stacked Bi-LSTM, then Linear -> ReLU -> Linear.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct Arch {
    /// Features per frame: [`N_FEATURES`] (11, the paper) or [`MAX_INPUTS`] (14, with the
    /// physics features); must match the blob's feature list.
    pub inputs: u16,
    /// Hidden size h of every LSTM direction (the paper: 256).
    pub hidden: u16,
    /// Stacked bidirectional layers (the paper: 2).
    pub layers: u8,
    /// Window length L in frames (the paper: 40).
    pub window: u16,
    /// Width of the head's hidden Linear layer.
    pub head_hidden: u16,
    /// Outputs; must be 3 (U_N, U_E, U_D).
    pub outputs: u8,
}

/// Largest sizes the blob format accepts. Every host runs all of it: the host estimator
/// ([`crate::HostEstimator`]) is sized from these limits, so a valid blob never meets a
/// smaller host capacity. They cover the paper's h = 256, L = 40, 2 layers with room (4
/// layers, L = 64, a 256-wide head) at 276 KB of host scratch; firmware sizes its own.
pub const FORMAT_MAX: Arch = Arch {
    inputs: MAX_INPUTS as u16,
    hidden: 256,
    layers: 4,
    window: 64,
    head_hidden: 256,
    outputs: N_OUTPUTS as u8,
};

impl Arch {
    /// The paper's network: 2 layers, h = 256, L = 40. The head width is not printed in the
    /// paper; we take 256.
    pub const PAPER: Self = Self {
        inputs: N_FEATURES as u16,
        hidden: 256,
        layers: 2,
        window: 40,
        head_hidden: 256,
        outputs: N_OUTPUTS as u8,
    };

    /// The project's default model, sized for a Cortex-M4F flight controller: the paper's
    /// 2 layers and L = 40 with h = 16 and a 32-wide head (flash, RAM and instruction counts
    /// are measured in the README's benchmark section).
    pub const DEFAULT: Self = Self {
        inputs: N_FEATURES as u16,
        hidden: 16,
        layers: 2,
        window: 40,
        head_hidden: 32,
        outputs: N_OUTPUTS as u8,
    };

    const fn h(&self) -> usize {
        self.hidden as usize
    }

    /// Input width of `layer`: the features for layer 0, `2 h` (forward ++ reverse) above.
    pub const fn layer_inputs(&self, layer: usize) -> usize {
        if layer == 0 {
            self.inputs as usize
        } else {
            2 * self.h()
        }
    }

    /// f32 values of one (layer, direction): W_ih `[4h, in]`, b_ih `[4h]`, W_hh `[4h, h]`, b_hh `[4h]`.
    pub const fn direction_params(&self, layer: usize) -> usize {
        let g = 4 * self.h();
        g * self.layer_inputs(layer) + g + g * self.h() + g
    }

    /// f32 values of the head: W1 `[head, 2h]`, b1 `[head]`, W2 `[3, head]`, b2 `[3]`.
    pub const fn head_params(&self) -> usize {
        let hh = self.head_hidden as usize;
        let o = self.outputs as usize;
        hh * 2 * self.h() + hh + o * hh + o
    }

    /// Total f32 values in the tensor section.
    pub const fn param_count(&self) -> usize {
        let mut n = self.head_params();
        let mut l = 0;
        while l < self.layers as usize {
            n += 2 * self.direction_params(l);
            l += 1;
        }
        n
    }

    /// f32 scratch one inference needs (see [`crate::BiLstmModel::infer`]).
    pub const fn scratch_len(&self) -> usize {
        let h = self.h();
        let seq = self.window as usize * 2 * h;
        let seq_buffers = if self.layers >= 3 {
            2
        } else if self.layers == 2 {
            1
        } else {
            0
        };
        self.window as usize * self.inputs as usize
            + seq_buffers * seq
            + 4 * h // gate pre-activations
            + 3 * h // h_prev, h_new, c
            + 2 * h // head input
            + self.head_hidden as usize
    }

    /// Multiply-adds of one inference as the core computes it: full forward and reverse
    /// passes below the top layer, the top forward pass, a single reverse step at the last
    /// frame (no recurrent product at a zero state), and the head.
    pub const fn macs_per_inference(&self) -> usize {
        let h = self.h();
        let w = self.window as usize;
        let mut n = 0;
        let mut l = 0;
        while l < self.layers as usize {
            let step = 4 * h * (self.layer_inputs(l) + h);
            let first = 4 * h * self.layer_inputs(l);
            let passes = if l + 1 == self.layers as usize { 1 } else { 2 };
            n += passes * (first + w.saturating_sub(1) * step);
            if l + 1 == self.layers as usize {
                n += first;
            }
            l += 1;
        }
        let hh = self.head_hidden as usize;
        n + hh * 2 * h + self.outputs as usize * hh
    }

    /// Transcendental calls (sigmoid or tanh) of one inference: 5 per unit and step (0 for
    /// an architecture without layers or window; never underflows).
    pub const fn activations_per_inference(&self) -> usize {
        let h = self.h();
        let w = self.window as usize;
        let layers = self.layers as usize;
        if layers == 0 || w == 0 {
            return 0;
        }
        5 * h * (2 * w * (layers - 1) + w + 1)
    }

    /// Checks the fixed sizes (inputs 11 or 14, outputs 3, nothing zero) and the format limits.
    pub fn validate(&self) -> Result<(), BlobError> {
        let inputs = if usize::from(self.inputs) == MAX_INPUTS {
            MAX_INPUTS
        } else {
            N_FEATURES
        };
        let fixed = [
            (Field::Inputs, u32::from(self.inputs), inputs as u32),
            (Field::Outputs, u32::from(self.outputs), N_OUTPUTS as u32),
        ];
        for (field, found, expected) in fixed {
            if found != expected {
                return Err(BlobError::ShapeMismatch {
                    field,
                    found,
                    expected,
                });
            }
        }
        let sizes = [
            (
                Field::Hidden,
                u32::from(self.hidden),
                u32::from(FORMAT_MAX.hidden),
            ),
            (
                Field::Layers,
                u32::from(self.layers),
                u32::from(FORMAT_MAX.layers),
            ),
            (
                Field::Window,
                u32::from(self.window),
                u32::from(FORMAT_MAX.window),
            ),
            (
                Field::HeadHidden,
                u32::from(self.head_hidden),
                u32::from(FORMAT_MAX.head_hidden),
            ),
        ];
        for (field, value, capacity) in sizes {
            if value == 0 {
                return Err(BlobError::ShapeMismatch {
                    field,
                    found: 0,
                    expected: 1,
                });
            }
            if value > capacity {
                return Err(BlobError::CapacityExceeded {
                    field,
                    value,
                    capacity,
                });
            }
        }
        Ok(())
    }

    /// The tensors in blob order, with shapes and offsets (in f32 values).
    pub fn tensors(&self) -> impl Iterator<Item = TensorSpec> + '_ {
        let per_layer = 8;
        let n = self.layers as usize * per_layer + 4;
        let mut offset = 0;
        (0..n).map(move |i| {
            let (kind, layer, reverse, rows, cols) = if i < self.layers as usize * per_layer {
                let layer = i / per_layer;
                let reverse = (i / 4) % 2 == 1;
                let g = 4 * self.h();
                let (kind, cols) = match i % 4 {
                    0 => (TensorKind::InputWeight, self.layer_inputs(layer)),
                    1 => (TensorKind::InputBias, 1),
                    2 => (TensorKind::HiddenWeight, self.h()),
                    _ => (TensorKind::HiddenBias, 1),
                };
                (kind, layer as u8, reverse, g, cols)
            } else {
                let hh = self.head_hidden as usize;
                let o = self.outputs as usize;
                let (kind, rows, cols) = match i - self.layers as usize * per_layer {
                    0 => (TensorKind::HeadWeight1, hh, 2 * self.h()),
                    1 => (TensorKind::HeadBias1, hh, 1),
                    2 => (TensorKind::HeadWeight2, o, hh),
                    _ => (TensorKind::HeadBias2, o, 1),
                };
                (kind, self.layers, false, rows, cols)
            };
            let spec = TensorSpec {
                kind,
                layer,
                reverse,
                rows,
                cols,
                offset,
            };
            offset += rows * cols;
            spec
        })
    }

    /// Rearranges `logical` (every tensor row-major, in [`Arch::tensors`] order) into the
    /// stored layout ([`TensorSpec::stored_index`]); values past either slice are skipped.
    pub fn to_stored(&self, logical: &[f32], stored: &mut [f32]) {
        for t in self.tensors() {
            for (i, v) in logical.iter().enumerate().skip(t.offset).take(t.len()) {
                if let Some(d) = stored.get_mut(t.offset + t.stored_of(i - t.offset)) {
                    *d = *v;
                }
            }
        }
    }

    /// The inverse of [`Arch::to_stored`]: the stored layout back to row-major tensors.
    pub fn to_logical(&self, stored: &[f32], logical: &mut [f32]) {
        for t in self.tensors() {
            for (i, v) in stored.iter().enumerate().skip(t.offset).take(t.len()) {
                if let Some((r, c)) = t.element_at(i - t.offset)
                    && let Some(d) = logical.get_mut(t.offset + r * t.cols + c)
                {
                    *d = *v;
                }
            }
        }
    }

    /// The tensor holding flat value index `index`, and the index within it.
    pub fn locate(&self, index: usize) -> Option<(TensorSpec, usize)> {
        self.tensors()
            .find(|t| index >= t.offset && index < t.offset + t.len())
            .map(|t| (t, index - t.offset))
    }
}

/// What a tensor is. LSTM weights are row-major `[out, in]` (the transpose of burn's
/// `Linear.weight`, which is `[in, out]`); gate blocks of `4h` rows are in burn's field order
/// input, forget, output, cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TensorKind {
    /// W_ih, `[4h, in]`: the four gates' `input_transform.weight`, transposed and stacked.
    InputWeight,
    /// b_ih, `[4h]`: the four gates' `input_transform.bias`.
    InputBias,
    /// W_hh, `[4h, h]`: the four gates' `hidden_transform.weight`, transposed and stacked.
    HiddenWeight,
    /// b_hh, `[4h]`: the four gates' `hidden_transform.bias`.
    HiddenBias,
    /// Head W1, `[head, 2h]`.
    HeadWeight1,
    /// Head b1, `[head]`.
    HeadBias1,
    /// Head W2, `[3, head]`.
    HeadWeight2,
    /// Head b2, `[3]`.
    HeadBias2,
}

/// One tensor of the blob: what it is, where it belongs, its shape and offset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TensorSpec {
    /// What the tensor is.
    pub kind: TensorKind,
    /// LSTM layer (0 = bottom); equal to `layers` for the head.
    pub layer: u8,
    /// Reverse direction of the layer (false for the head).
    pub reverse: bool,
    /// Rows (outputs); the length for biases.
    pub rows: usize,
    /// Columns (inputs); 1 for biases.
    pub cols: usize,
    /// Offset in the tensor section, in f32 values.
    pub offset: usize,
}

/// Rows per block of the stored weight layout (format 4).
pub const ROW_BLOCK: usize = 4;

impl TensorSpec {
    /// Number of f32 values.
    pub const fn len(&self) -> usize {
        self.rows * self.cols
    }

    /// Rows in the block that starts at row `first` (the last block holds the rows left).
    const fn block_rows(&self, first: usize) -> usize {
        if self.rows - first < ROW_BLOCK {
            self.rows - first
        } else {
            ROW_BLOCK
        }
    }

    /// Where element `(row, col)` is stored within the tensor (format 4): rows in blocks of
    /// [`ROW_BLOCK`], each block column by column (the block's rows of column 0, then of
    /// column 1, ...), the last block holding the rows left. So a kernel reads each block's
    /// weights in the order it consumes them: one column of four rows per input value. A
    /// bias (one column) is stored in order.
    pub const fn stored_index(&self, row: usize, col: usize) -> usize {
        let first = row / ROW_BLOCK * ROW_BLOCK;
        first * self.cols + col * self.block_rows(first) + (row - first)
    }

    /// Where the value at row-major index `index` within the tensor is stored.
    pub const fn stored_of(&self, index: usize) -> usize {
        self.stored_index(index / self.cols, index % self.cols)
    }

    /// The `(row, col)` stored at `index` within the tensor: the inverse of
    /// [`TensorSpec::stored_index`] (`None` outside the tensor).
    pub const fn element_at(&self, index: usize) -> Option<(usize, usize)> {
        if index >= self.len() {
            return None;
        }
        let first = index / (ROW_BLOCK * self.cols) * ROW_BLOCK;
        let in_block = self.block_rows(first);
        let within = index - first * self.cols;
        Some((first + within % in_block, within / in_block))
    }

    /// True for an empty tensor (never, for a validated architecture).
    pub const fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tensor_specs_tile_the_parameter_count() {
        for arch in [Arch::PAPER, Arch::DEFAULT] {
            let mut end = 0;
            for t in arch.tensors() {
                assert_eq!(t.offset, end);
                end += t.len();
            }
            assert_eq!(end, arch.param_count());
            assert_eq!(arch.tensors().count(), 8 * arch.layers as usize + 4);
        }
        // Paper model: about 2 M parameters (DESIGN.md).
        let n = Arch::PAPER.param_count();
        assert!((2_000_000..2_400_000).contains(&n), "{n}");
    }

    #[test]
    fn the_stored_layout_is_a_permutation_with_its_inverse() {
        use std::vec::Vec;
        let mut a = Arch::DEFAULT;
        a.head_hidden = 7; // a partial last block in the head's first matrix
        let n = a.param_count();
        let logical: Vec<f32> = (0..n).map(|i| i as f32).collect();
        let mut stored = std::vec![f32::NAN; n];
        a.to_stored(&logical, &mut stored);
        let mut seen: Vec<usize> = stored.iter().map(|v| *v as usize).collect();
        seen.sort_unstable();
        assert!(seen.iter().enumerate().all(|(i, v)| i == *v));
        let mut back = std::vec![f32::NAN; n];
        a.to_logical(&stored, &mut back);
        assert_eq!(back, logical);
        // Four rows column by column: W_ih of layer 0 starts with column 0 of rows 0-3, then
        // column 1; the head's 3-row output matrix is one block of 3.
        let c = a.tensors().next().unwrap().cols as f32;
        assert_eq!(stored[..5], [0.0, c, 2.0 * c, 3.0 * c, 1.0]);
        let out = a.tensors().nth(8 * a.layers as usize + 2).unwrap();
        assert_eq!(out.stored_index(2, 1), 5);
        assert_eq!(out.element_at(5), Some((2, 1)));
        assert_eq!(out.element_at(out.len()), None);
    }

    #[test]
    fn locate_names_the_tensor() {
        let a = Arch::DEFAULT;
        let (t, i) = a.locate(a.direction_params(0) + 3).unwrap();
        assert_eq!(
            (t.kind, t.layer, t.reverse, i),
            (TensorKind::InputWeight, 0, true, 3)
        );
        let (t, _) = a.locate(a.param_count() - 1).unwrap();
        assert_eq!(t.kind, TensorKind::HeadBias2);
        assert!(a.locate(a.param_count()).is_none());
    }

    #[test]
    fn counts_of_an_unvalidated_arch_do_not_underflow() {
        let mut a = Arch::DEFAULT;
        a.layers = 0;
        a.window = 0;
        assert_eq!(a.activations_per_inference(), 0);
        let _ = a.macs_per_inference();
        a.layers = 2;
        assert_eq!(a.activations_per_inference(), 0);
        let _ = a.macs_per_inference();
    }

    #[test]
    fn validation_rejects_bad_shapes() {
        assert!(Arch::PAPER.validate().is_ok());
        let mut a = Arch::DEFAULT;
        a.inputs = 10;
        assert!(matches!(
            a.validate(),
            Err(BlobError::ShapeMismatch {
                field: Field::Inputs,
                ..
            })
        ));
        let mut a = Arch::DEFAULT;
        a.hidden = 257;
        assert!(matches!(
            a.validate(),
            Err(BlobError::CapacityExceeded {
                field: Field::Hidden,
                ..
            })
        ));
        let mut a = Arch::DEFAULT;
        a.layers = 0;
        assert!(matches!(
            a.validate(),
            Err(BlobError::ShapeMismatch {
                field: Field::Layers,
                ..
            })
        ));
    }
}
