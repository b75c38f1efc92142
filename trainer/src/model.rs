//! The paper's network in burn: stacked bidirectional LSTM layers, the top layer's output at
//! the last step, then Linear(2h -> head) -> ReLU -> Dropout(0.2) -> Linear(head -> 3).
//!
//! The LSTM is written here rather than taken from burn's `BiLstm`, with the same semantics
//! (checked against `BiLstm` in `tests/export.rs`), for speed: each time step stays its own
//! `[B, C]` tensor. Slicing one step out of a tracked `[B, T, C]` tensor makes its backward
//! build a zero tensor of the whole source per step; and since only the top layer's last
//! output feeds the head, its reverse direction runs a single step (at `t = L - 1` the reverse
//! pass has seen only the last frame), as the core's inference does.
//!
//! Each direction holds its four gates fused: `input` is `Linear(in -> 4h)` and `hidden` is
//! `Linear(h -> 4h)`, column blocks in burn's gate order input, forget, output, cell. Both
//! biases are kept, as burn's gates have them, so the exported blob is exactly burn's model.

use burn::config::Config;
use burn::module::Module;
use burn::nn::{Dropout, DropoutConfig, Linear, LinearConfig};
use burn::tensor::activation::{relu, sigmoid};
use burn::tensor::{Device, Tensor};
use estimator_core::{Arch, N_OUTPUTS};

/// Shape and regularisation of [`WindLstm`]; converts from and to the core's [`Arch`], so
/// the shape is defined once.
#[derive(Config, Debug, PartialEq)]
pub struct WindLstmConfig {
    /// Hidden size h of each LSTM direction.
    #[config(default = "Arch::DEFAULT.hidden as usize")]
    pub hidden: usize,
    /// Stacked bidirectional layers.
    #[config(default = "Arch::DEFAULT.layers as usize")]
    pub layers: usize,
    /// Width of the head's hidden layer.
    #[config(default = "Arch::DEFAULT.head_hidden as usize")]
    pub head_hidden: usize,
    /// Window length L, frames.
    #[config(default = "Arch::DEFAULT.window as usize")]
    pub window: usize,
    /// Dropout probability between the head's Linear layers (the paper: 0.2).
    #[config(default = 0.2)]
    pub dropout: f64,
    /// Input features per frame: the paper's 11, or 14 for the hybrid that also takes the
    /// drag inversion ([`estimator_core::FeatureSet`]).
    #[config(default = "Arch::DEFAULT.inputs as usize")]
    pub inputs: usize,
}

impl WindLstmConfig {
    /// The configuration of `arch` (dropout 0.2).
    pub fn from_arch(arch: &Arch) -> Self {
        Self::new()
            .with_hidden(arch.hidden.into())
            .with_layers(arch.layers.into())
            .with_head_hidden(arch.head_hidden.into())
            .with_window(arch.window.into())
            .with_inputs(arch.inputs.into())
    }

    /// The core's architecture of this configuration (sizes beyond the format's integer
    /// widths saturate, and the core's validation then refuses them by name).
    pub fn arch(&self) -> Arch {
        let u16_of = |v: usize| u16::try_from(v).unwrap_or(u16::MAX);
        Arch {
            inputs: u16_of(self.inputs),
            hidden: u16_of(self.hidden),
            layers: u8::try_from(self.layers).unwrap_or(u8::MAX),
            window: u16_of(self.window),
            head_hidden: u16_of(self.head_hidden),
            outputs: N_OUTPUTS as u8,
        }
    }

    /// Builds the model with burn's default initialisers (seed the device first).
    pub fn init(&self, device: &Device) -> WindLstm {
        let layers = (0..self.layers)
            .map(|l| {
                let inputs = if l == 0 { self.inputs } else { 2 * self.hidden };
                BiLayer {
                    forward: LstmDirection::new(inputs, self.hidden, device),
                    reverse: LstmDirection::new(inputs, self.hidden, device),
                }
            })
            .collect();
        WindLstm {
            layers,
            head1: LinearConfig::new(2 * self.hidden, self.head_hidden).init(device),
            dropout: DropoutConfig::new(self.dropout).init(),
            head2: LinearConfig::new(self.head_hidden, N_OUTPUTS).init(device),
        }
    }
}

/// One LSTM direction with fused gates (order input, forget, output, cell).
#[derive(Module, Debug)]
pub struct LstmDirection {
    /// `W_ih` as burn stores it, `[in, 4h]`, with `b_ih`.
    pub input: Linear,
    /// `W_hh`, `[h, 4h]`, with `b_hh`.
    pub hidden: Linear,
}

type State = (Tensor<2>, Tensor<2>);

impl LstmDirection {
    fn new(inputs: usize, hidden: usize, device: &Device) -> Self {
        Self {
            input: LinearConfig::new(inputs, 4 * hidden).init(device),
            hidden: LinearConfig::new(hidden, 4 * hidden).init(device),
        }
    }

    /// One step: `x` `[B, in]` and the previous (h, c), or `None` for the zero state.
    /// Returns the new (h, c).
    pub fn step(&self, x: Tensor<2>, state: Option<&State>) -> State {
        let z = self.input.forward(x);
        let z = match state {
            Some((h, _)) => z + self.hidden.forward(h.clone()),
            // W_hh 0 + b_hh: the bias alone, broadcast over the batch.
            None => match &self.hidden.bias {
                Some(b) => z + b.val().unsqueeze_dim(0),
                None => z,
            },
        };
        let mut gates = z.chunk(4, 1).into_iter();
        let mut next = || {
            gates
                .next()
                .unwrap_or_else(|| unreachable!("chunk(4) gives 4"))
        };
        let i = sigmoid(next());
        let f = sigmoid(next());
        let o = sigmoid(next());
        let g = next().tanh();
        let c = match state {
            Some((_, c)) => f * c.clone() + i * g,
            None => i * g,
        };
        (o * c.clone().tanh(), c)
    }

    /// The hidden state after every step of `seq`, in the order the steps were given.
    fn run<'a>(&self, seq: impl Iterator<Item = &'a Tensor<2>>) -> Vec<Tensor<2>> {
        let mut state: Option<State> = None;
        seq.map(|x| {
            let s = self.step(x.clone(), state.as_ref());
            let h = s.0.clone();
            state = Some(s);
            h
        })
        .collect()
    }
}

/// A bidirectional layer: a forward and a reverse [`LstmDirection`].
#[derive(Module, Debug)]
pub struct BiLayer {
    /// Runs t = 0 .. L.
    pub forward: LstmDirection,
    /// Runs t = L-1 .. 0.
    pub reverse: LstmDirection,
}

impl BiLayer {
    /// Every step's output `cat([forward_t, reverse_t], 1)`, `[B, 2h]` each.
    fn full(&self, seq: &[Tensor<2>]) -> Vec<Tensor<2>> {
        let fwd = self.forward.run(seq.iter());
        let mut rev = self.reverse.run(seq.iter().rev());
        rev.reverse();
        fwd.into_iter()
            .zip(rev)
            .map(|(f, r)| Tensor::cat(vec![f, r], 1))
            .collect()
    }

    /// The output at the last step only: the forward pass over all steps, the reverse pass
    /// one step from the zero state.
    fn last(&self, seq: &[Tensor<2>]) -> Tensor<2> {
        let f = self.forward.run(seq.iter()).pop();
        let r = seq.last().map(|x| self.reverse.step(x.clone(), None).0);
        match (f, r) {
            (Some(f), Some(r)) => Tensor::cat(vec![f, r], 1),
            _ => unreachable!("a window has at least one frame"),
        }
    }
}

/// The Bi-LSTM wind estimator.
#[derive(Module, Debug)]
pub struct WindLstm {
    /// Stacked bidirectional layers, bottom first.
    pub layers: Vec<BiLayer>,
    /// Linear(2h -> head), then ReLU.
    pub head1: Linear,
    /// Dropout (training only).
    pub dropout: Dropout,
    /// Linear(head -> 3): normalised (U_N, U_E, U_D).
    pub head2: Linear,
}

impl WindLstm {
    /// Normalised window, one `[B, inputs]` tensor per step (oldest first) -> normalised wind
    /// `[B, 3]`.
    pub fn forward(&self, steps: &[Tensor<2>]) -> Tensor<2> {
        assert!(!steps.is_empty(), "a window has at least one frame");
        let mut seq: Vec<Tensor<2>> = steps.to_vec();
        let top = self.layers.len().saturating_sub(1);
        for layer in &self.layers[..top] {
            seq = layer.full(&seq);
        }
        let last = self.layers[top].last(&seq);
        let x = relu(self.head1.forward(last));
        self.head2.forward(self.dropout.forward(x))
    }

    /// The same from a `[B, L, inputs]` window tensor.
    pub fn forward_window(&self, x: Tensor<3>) -> Tensor<2> {
        let steps: Vec<Tensor<2>> = x.iter_dim(1).map(|s| s.squeeze_dim(1)).collect();
        self.forward(&steps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_configuration_is_the_cores_default_architecture() {
        assert_eq!(WindLstmConfig::new().arch(), Arch::DEFAULT);
    }
}
