//! Export of a trained run to the core's weight blob, and the way back for checks.
//!
//! The flat tensor vector follows [`Arch::tensors`] (estimator-core's README): per layer and
//! direction `W_ih [4h, in]`, `b_ih`, `W_hh [4h, h]`, `b_hh`, then the head. burn's `Linear`
//! stores `[in, out]`, so every matrix is transposed; the fused gate columns are already in
//! burn's gate order (input, forget, output, cell), which is the blob's row-block order.

use crate::data::MIN_STD;
use crate::model::{LstmDirection, WindLstm, WindLstmConfig};
use crate::training::{
    RunDir, load_config, load_envelope, load_model, load_norm, load_trained_for,
};
use anyhow::{Context, Result, bail};
use burn::module::Param;
use burn::nn::Linear;
use burn::tensor::{Device, Tensor, TensorData};
use estimator_core::{Arch, Blob, ModelMeta, NormStats, TensorKind, TensorSpec, WeightSlice};
use sim_host::output::write_atomic;
use std::path::Path;

/// Row-major values of a burn `Linear` weight `[in, out]` transposed to `[out, in]`.
fn transposed(weight: Tensor<2>) -> Result<Vec<f32>> {
    let [rows_in, cols_out] = weight.dims();
    let v = values(weight)?;
    let mut out = vec![0.0; v.len()];
    for i in 0..rows_in {
        for o in 0..cols_out {
            out[o * rows_in + i] = v[i * cols_out + o];
        }
    }
    Ok(out)
}

fn values<const D: usize>(t: Tensor<D>) -> Result<Vec<f32>> {
    t.into_data()
        .try_to_vec::<f32>()
        .map_err(|e| anyhow::anyhow!("reading a tensor: {e:?}"))
}

fn bias(linear: &Linear) -> Result<Vec<f32>> {
    match &linear.bias {
        Some(b) => values(b.val()),
        None => bail!("a Linear layer without bias: the blob format needs every bias"),
    }
}

fn direction<'m>(model: &'m WindLstm, spec: &TensorSpec) -> Result<&'m LstmDirection> {
    let layer = model
        .layers
        .get(spec.layer as usize)
        .with_context(|| format!("the model has no layer {}", spec.layer))?;
    Ok(if spec.reverse {
        &layer.reverse
    } else {
        &layer.forward
    })
}

/// The model's parameters as the blob's flat tensor section for `arch`.
pub fn flatten(model: &WindLstm, arch: &Arch) -> Result<Vec<f32>> {
    let mut flat = Vec::with_capacity(arch.param_count());
    for spec in arch.tensors() {
        let v = match spec.kind {
            TensorKind::InputWeight => transposed(direction(model, &spec)?.input.weight.val())?,
            TensorKind::InputBias => bias(&direction(model, &spec)?.input)?,
            TensorKind::HiddenWeight => transposed(direction(model, &spec)?.hidden.weight.val())?,
            TensorKind::HiddenBias => bias(&direction(model, &spec)?.hidden)?,
            TensorKind::HeadWeight1 => transposed(model.head1.weight.val())?,
            TensorKind::HeadBias1 => bias(&model.head1)?,
            TensorKind::HeadWeight2 => transposed(model.head2.weight.val())?,
            TensorKind::HeadBias2 => bias(&model.head2)?,
        };
        if v.len() != spec.len() {
            bail!(
                "{:?} of layer {} ({}): {} values, the architecture needs {} ({} x {})",
                spec.kind,
                spec.layer,
                if spec.reverse { "reverse" } else { "forward" },
                v.len(),
                spec.len(),
                spec.rows,
                spec.cols
            );
        }
        flat.extend(v);
    }
    Ok(flat)
}

/// Deviations below [`MIN_STD`] raised to it: a constant feature must not divide by ~0.
pub fn clamp_norm(mut norm: NormStats) -> NormStats {
    for s in norm
        .feature_std
        .iter_mut()
        .chain(norm.target_std.iter_mut())
    {
        *s = s.max(MIN_STD);
    }
    norm
}

/// The blob bytes for `arch`, `meta`, `norm` and `tensors`, checked by the core's own parser
/// (touch point with the core's blob encoder: kept in this one function).
pub fn encode_blob(
    arch: &Arch,
    meta: &ModelMeta,
    norm: &NormStats,
    tensors: &[f32],
) -> Result<Vec<u8>> {
    let len = estimator_core::blob::encoded_len(arch, meta, norm)
        .map_err(|e| anyhow::anyhow!("blob size for {arch:?}: {e}"))?;
    let mut bytes = vec![0u8; len];
    let n = estimator_core::blob::encode(arch, meta, norm, tensors, &mut bytes)
        .map_err(|e| anyhow::anyhow!("encoding the blob: {e}"))?;
    bytes.truncate(n);
    Blob::new_checked(&bytes).map_err(|e| anyhow::anyhow!("the encoded blob is refused: {e}"))?;
    Ok(bytes)
}

/// What [`export`] wrote.
#[derive(Debug)]
pub struct ExportSummary {
    /// The architecture.
    pub arch: Arch,
    /// Blob size, bytes.
    pub bytes: usize,
}

/// `trainer export RUN OUT`: the run's best model as a blob at `out`, written atomically and
/// reloaded with `Blob::new_checked`.
pub fn export(run_dir: &Path, out: &Path) -> Result<ExportSummary> {
    let run = RunDir(run_dir.to_path_buf());
    let config = load_config(&run)?;
    let norm = clamp_norm(load_norm(&run)?);
    let device = crate::training::device();
    let model = load_model(&run, &config.model, &device)?;
    let arch = config.model.arch();
    let mut meta = config.meta(load_envelope(&run)?)?;
    meta.trained_for = load_trained_for(&run)?;
    let bytes = encode_blob(&arch, &meta, &norm, &flatten(&model, &arch)?)?;
    write_atomic(out, &bytes).with_context(|| format!("writing {}", out.display()))?;
    let back = std::fs::read(out).with_context(|| format!("reading back {}", out.display()))?;
    Blob::new_checked(&back).map_err(|e| anyhow::anyhow!("{}: {e}", out.display()))?;
    Ok(ExportSummary {
        arch,
        bytes: back.len(),
    })
}

/// Refuses a blob whose architecture differs from `expected`, naming the first field.
pub fn check_arch(found: &Arch, expected: &Arch) -> Result<()> {
    let fields = [
        (
            "inputs",
            u32::from(found.inputs),
            u32::from(expected.inputs),
        ),
        ("hidden", found.hidden.into(), expected.hidden.into()),
        ("layers", found.layers.into(), expected.layers.into()),
        ("window", found.window.into(), expected.window.into()),
        (
            "head_hidden",
            found.head_hidden.into(),
            expected.head_hidden.into(),
        ),
        ("outputs", found.outputs.into(), expected.outputs.into()),
    ];
    for (name, f, e) in fields {
        if f != e {
            bail!("the blob's architecture has {name} = {f}, this model needs {name} = {e}");
        }
    }
    Ok(())
}

/// A burn model holding a blob's weights, for a model of `config`'s architecture; a blob of
/// another architecture is refused by field name.
pub fn model_from_blob(bytes: &[u8], config: &WindLstmConfig, device: &Device) -> Result<WindLstm> {
    let blob = Blob::new_checked(bytes).map_err(|e| anyhow::anyhow!("weight blob: {e}"))?;
    let arch = *blob.arch();
    check_arch(&arch, &config.arch())?;
    // The blob stores its weights blocked (format 4); burn's tensors are row-major.
    let stored: Vec<f32> = blob.tensors().values().collect();
    let mut flat = vec![0.0f32; stored.len()];
    arch.to_logical(&stored, &mut flat);
    let mut model = config.init(device);
    for spec in arch.tensors() {
        let v = flat[spec.offset..spec.offset + spec.len()].to_vec();
        let matrix = || {
            // [out, in] row-major -> burn's [in, out].
            let t =
                Tensor::<2>::from_data(TensorData::new(v.clone(), [spec.rows, spec.cols]), device);
            Param::from_tensor(t.transpose())
        };
        let vector = || {
            Some(Param::from_tensor(Tensor::<1>::from_data(
                TensorData::new(v.clone(), [spec.rows]),
                device,
            )))
        };
        let layer = spec.layer as usize;
        fn pick(m: &mut WindLstm, layer: usize, reverse: bool) -> &mut LstmDirection {
            let l = &mut m.layers[layer];
            if reverse {
                &mut l.reverse
            } else {
                &mut l.forward
            }
        }
        let dir = |m| pick(m, layer, spec.reverse);
        match spec.kind {
            TensorKind::InputWeight => dir(&mut model).input.weight = matrix(),
            TensorKind::InputBias => dir(&mut model).input.bias = vector(),
            TensorKind::HiddenWeight => dir(&mut model).hidden.weight = matrix(),
            TensorKind::HiddenBias => dir(&mut model).hidden.bias = vector(),
            TensorKind::HeadWeight1 => model.head1.weight = matrix(),
            TensorKind::HeadBias1 => model.head1.bias = vector(),
            TensorKind::HeadWeight2 => model.head2.weight = matrix(),
            TensorKind::HeadBias2 => model.head2.bias = vector(),
        }
    }
    Ok(model)
}
