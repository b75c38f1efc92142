//! The PINN against cases with known answers: forward-mode derivatives against finite
//! differences of the network, the divergence term training, and uniform and linearly sheared
//! winds recovered from a few vertical profiles.

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Tensor, TensorData};
use pinn::data::{Observation, Scaling, Window};
use pinn::loss::{Batch, LossConfig, divergence, loss};
use pinn::model::{Activation, MeanBranch, PinnConfig, input_tensor, weighted_least_squares};
use pinn::power_law::PowerLawProfile;
use pinn::scores::{GridSpec, grid_points, predict, score};
use pinn::training::{TrainConfig, device, train};
use sim_host::atmosphere::WindNed;

fn window() -> Window {
    Window {
        north: [-100.0, 100.0],
        east: [-100.0, 100.0],
        height: [0.0, 500.0],
        t: [0.0, 100.0],
    }
}

fn values(t: Tensor<2>) -> Vec<f32> {
    t.into_data().try_into_vec::<f32>().unwrap()
}

#[test]
fn forward_tangents_match_finite_differences() {
    let s = Scaling::new(window());
    let dev = device();
    // The two activations, and the network split U = M(z) + u' with each mean branch.
    for (act, mean) in [
        (Activation::Tanh, None),
        (Activation::Silu, None),
        (
            Activation::Tanh,
            Some(MeanBranch::Mlp { width: 8, depth: 2 }),
        ),
        (Activation::Tanh, Some(MeanBranch::Legendre { degree: 5 })),
        (Activation::Tanh, Some(MeanBranch::PowerLaw)),
    ] {
        let power_law = mean == Some(MeanBranch::PowerLaw);
        dev.seed(11);
        let cfg = PinnConfig::new()
            .with_activation(act)
            .with_width(32)
            .with_depth(3)
            .with_mean(mean);
        let mut model = cfg.init([0.5, -1.0, 0.0], [2.0, 1.5, 0.5], &dev);
        if power_law {
            // A sheared, veering profile with a vertical wind, so every derivative is live.
            let truth = PowerLawProfile {
                u_ref: 3.0,
                alpha: 0.25,
                gamma0: 1.0,
                veer_per_km: 0.6,
                u_d: 0.2,
            };
            let height: Vec<f64> = (0..50).map(|i| 10.0 * i as f64).collect();
            let wind: Vec<[f64; 3]> = height.iter().map(|h| truth.at(*h)).collect();
            let weight = vec![[1.0; 3]; height.len()];
            let fit = PowerLawProfile::fit(&height, &wind, &weight);
            model = model.start_mean_at_power_law([s.mean[2], s.std[2]], fit.as_ref());
            // Exact samples: the start is the profile itself.
            let p = model.power_law_profile().expect("a power-law branch");
            assert!((p.alpha - truth.alpha).abs() < 1e-4, "{p:?}");
            assert!((p.veer_per_km - truth.veer_per_km).abs() < 1e-4, "{p:?}");
            assert!((p.u_d - truth.u_d).abs() < 1e-6, "{p:?}");
        }
        let pts = [
            [10.0, -30.0, 120.0, 40.0],
            [-70.0, 55.0, 420.0, 90.0],
            [0.0, 0.0, 5.0, 1.0],
        ];
        let jet = model.forward_jet(
            input_tensor(&s, &pts, &dev),
            &s.input_tangents(),
            &[0, 1, 2, 3],
        );
        let div = values(divergence(
            &model,
            input_tensor(&s, &pts, &dev),
            &s.input_tangents(),
        ));
        let h = [0.5, 0.5, 1.0, 0.2];
        let mut fd_div = [0f64; 3];
        for k in 0..4 {
            let d = values(jet.d[k].clone());
            for (i, p) in pts.iter().enumerate() {
                let (mut a, mut b) = (*p, *p);
                a[k] += h[k];
                b[k] -= h[k];
                let ya = values(model.forward(input_tensor(&s, &[a], &dev)));
                let yb = values(model.forward(input_tensor(&s, &[b], &dev)));
                for c in 0..3 {
                    let fd = (ya[c] as f64 - yb[c] as f64) / (2.0 * h[k]);
                    let got = d[i * 3 + c] as f64;
                    assert!(
                        (got - fd).abs() < 2e-5 + 1e-3 * fd.abs(),
                        "{act:?} point {i} d/dcoord{k} of component {c}: tangent {got:e}, finite difference {fd:e}"
                    );
                    // div = dU_N/dx + dU_E/dy - dU_D/dz (z up, U_D down).
                    match (k, c) {
                        (0, 0) | (1, 1) => fd_div[i] += fd,
                        (2, 2) => fd_div[i] -= fd,
                        _ => {}
                    }
                }
            }
        }
        for i in 0..3 {
            assert!(
                (div[i] as f64 - fd_div[i]).abs() < 5e-5,
                "{act:?} divergence at point {i}: {} vs finite differences {}",
                div[i],
                fd_div[i]
            );
        }
    }
}

#[test]
fn the_mean_branch_reads_height_only() {
    let s = Scaling::new(window());
    let dev = device();
    dev.seed(3);
    let model = PinnConfig::new()
        .with_width(16)
        .with_depth(2)
        .with_mean(Some(MeanBranch::Mlp { width: 8, depth: 2 }))
        .init([1.0, -2.0, 0.0], [2.0, 1.0, 0.5], &dev);
    // Same height, different place and time: M(z) = U - u' must agree, U must not.
    let pts = [[10.0, -30.0, 120.0, 40.0], [-70.0, 55.0, 120.0, 90.0]];
    let jet = model.forward_jet(input_tensor(&s, &pts, &dev), &s.input_tangents(), &[]);
    let u = values(jet.value);
    let turbulent = values(
        jet.turbulent
            .expect("a mean branch gives the turbulent part"),
    );
    let m: Vec<f32> = u.iter().zip(&turbulent).map(|(a, b)| a - b).collect();
    for c in 0..3 {
        assert!(
            (m[c] - m[3 + c]).abs() < 1e-5,
            "component {c}: M(z) {} at one point, {} at the other",
            m[c],
            m[3 + c]
        );
        assert!(
            (u[c] - u[3 + c]).abs() > 1e-4,
            "component {c}: U does not vary"
        );
    }
    // Without the branch there is no turbulent part to hold.
    let plain = PinnConfig::new()
        .with_width(16)
        .with_depth(2)
        .with_mean(None)
        .init([0.0; 3], [1.0; 3], &dev);
    let jet = plain.forward_jet(input_tensor(&s, &pts, &dev), &s.input_tangents(), &[]);
    assert!(jet.turbulent.is_none());
}

/// Least-squares residual rms of `ys` on polynomials of degree `d` in `xs` (monomials of xs
/// scaled to [-1, 1], through the solver the mean branch's start uses).
fn polynomial_fit_residual(xs: &[f64], ys: &[f64], d: usize) -> f64 {
    let (lo, hi) = (xs[0], xs[xs.len() - 1]);
    let basis: Vec<Vec<f64>> = xs
        .iter()
        .map(|x| {
            let u = 2.0 * (x - lo) / (hi - lo) - 1.0;
            (0..=d).map(|j| u.powi(j as i32)).collect()
        })
        .collect();
    let rows = basis.iter().zip(ys).map(|(p, y)| (p.as_slice(), *y, 1.0));
    let coef = weighted_least_squares(rows, d + 1).expect("distinct heights");
    let ss: f64 = basis
        .iter()
        .zip(ys)
        .map(|(p, y)| (p.iter().zip(&coef).map(|(a, c)| a * c).sum::<f64>() - y).powi(2))
        .sum();
    (ss / xs.len() as f64).sqrt()
}

#[test]
fn the_polynomial_mean_branch_is_a_polynomial_of_its_degree_in_height() {
    let s = Scaling::new(window());
    let dev = device();
    dev.seed(5);
    let degree = 3;
    let model = PinnConfig::new()
        .with_width(16)
        .with_depth(2)
        .with_mean(Some(MeanBranch::Legendre { degree }))
        .init([1.0, -2.0, 0.0], [2.0, 1.0, 0.5], &dev);
    // M(z) = U - u' at 21 heights through the window, each at a different place and time.
    let heights: Vec<f64> = (0..21).map(|i| 10.0 + 24.0 * i as f64).collect();
    let pts: Vec<[f64; 4]> = heights
        .iter()
        .enumerate()
        .map(|(i, z)| {
            [
                -60.0 + 6.0 * i as f64,
                40.0 - 4.0 * i as f64,
                *z,
                5.0 * i as f64,
            ]
        })
        .collect();
    let jet = model.forward_jet(input_tensor(&s, &pts, &dev), &s.input_tangents(), &[]);
    let u = values(jet.value);
    let turbulent = values(
        jet.turbulent
            .expect("a mean branch gives the turbulent part"),
    );
    for c in 0..3 {
        let m: Vec<f64> = (0..pts.len())
            .map(|i| (u[3 * i + c] - turbulent[3 * i + c]) as f64)
            .collect();
        let exact = polynomial_fit_residual(&heights, &m, degree);
        let lower = polynomial_fit_residual(&heights, &m, degree - 1);
        // Its own degree fits it to f32 rounding; one degree less cannot (random weights).
        assert!(
            exact < 2e-5,
            "component {c}: degree {degree} leaves {exact:e}"
        );
        assert!(
            lower > 1e-3,
            "component {c}: degree {} already fits ({lower:e})",
            degree - 1
        );
    }

    // Started at the least-squares profile of observations that follow a cubic, M(z) is that
    // cubic at every height, observed or not (and the MLP branch is left as it is).
    let cubic = |z: f64| {
        let u = z / 100.0;
        [
            1.0 + 0.8 * u - 0.05 * u * u,
            -3.0 + 0.02 * u * u * u,
            0.1 - 0.02 * u,
        ]
    };
    let obs_z: Vec<f64> = (0..40).map(|i| 5.0 + 12.0 * i as f64).collect();
    let z_scaled: Vec<f32> = obs_z
        .iter()
        .map(|z| s.input(0.0, 0.0, *z, 50.0)[2])
        .collect();
    let wind: Vec<[f64; 3]> = obs_z.iter().map(|z| cubic(*z)).collect();
    let model = model.start_mean_at_profile(&z_scaled, &wind, &vec![[1.0; 3]; wind.len()]);
    let probe: Vec<[f64; 4]> = [0.0, 77.0, 251.0, 498.0]
        .iter()
        .map(|z| [30.0, -20.0, *z, 70.0])
        .collect();
    let jet = model.forward_jet(input_tensor(&s, &probe, &dev), &s.input_tangents(), &[]);
    let u = values(jet.value);
    let turbulent = values(
        jet.turbulent
            .expect("a mean branch gives the turbulent part"),
    );
    for (i, p) in probe.iter().enumerate() {
        let want = cubic(p[2]);
        for c in 0..3 {
            let m = (u[3 * i + c] - turbulent[3 * i + c]) as f64;
            assert!(
                (m - want[c]).abs() < 1e-4,
                "height {} component {c}: M {m}, the observed cubic {}",
                p[2],
                want[c]
            );
        }
    }
}

#[test]
fn divergence_penalty_trains() {
    let s = Scaling::new(window());
    let dev = device().autodiff();
    dev.seed(5);
    let mut model = PinnConfig::new()
        .with_width(32)
        .with_depth(2)
        .init([0.0; 3], [1.0; 3], &dev);
    let mut optim = AdamConfig::new().init();
    let tangents = s.input_tangents();
    let mut sampler = pinn::data::CollocationSampler::new(s.window, 9);
    let cfg = LossConfig::new()
        .with_lambda_smooth(0.0)
        .with_lambda_taylor(0.0);
    let mut first = None;
    let mut last = 0.0;
    for _ in 0..150 {
        let cp = sampler.draw(256);
        let z = |n: usize, c: usize| {
            Tensor::<2>::from_data(TensorData::new(vec![0f32; n * c], [n, c]), &dev)
        };
        // Data weights zero: only the divergence drives the weights.
        let batch = Batch {
            data_x: input_tensor(&s, &cp[..8], &dev),
            data_y: z(8, 3),
            data_w: z(8, 3),
            colloc_x: input_tensor(&s, &cp, &dev),
            colloc_low: z(256, 1),
            low_fraction: 0.0,
            colloc_mean: z(256, 2),
            mean_speed: 1.0,
        };
        let (total, terms) = loss(&model, &batch, &tangents, &cfg);
        first.get_or_insert(terms.div);
        last = terms.div;
        let grads = GradientsParams::from_grads(total.backward(), &model);
        model = optim.step(3e-3, model, grads);
    }
    let first = first.unwrap();
    assert!(
        last < 0.05 * first,
        "mean squared divergence {first} -> {last}"
    );
    let _ = model.valid();
}

/// Five vertical profiles climbing 0 -> 500 m over 100 s through `wind`.
fn profiles(wind: impl Fn(f64) -> [f64; 3]) -> Vec<Observation> {
    let slots = [
        [0.0, 0.0],
        [50.0, 0.0],
        [-50.0, 0.0],
        [0.0, 50.0],
        [0.0, -50.0],
    ];
    let mut v = Vec::new();
    for s in slots {
        for i in 0..=500 {
            let t = i as f64 * 0.2;
            let z = 5.0 * t;
            let w = WindNed::from_array(wind(z));
            v.push(Observation {
                north: s[0],
                east: s[1],
                height: z,
                t,
                vehicle: 0,
                wind: w,
                sigma: None,
                truth: w,
            });
        }
    }
    v
}

/// Trains `model` (steady, no turbulence prior) on `wind` seen by five climbing columns and
/// requires the grid RMSE within `tol` in every component, from a start (the model before its
/// first step: output scaling, and the mean branch at its least-squares fit where it has one)
/// worse than `5 tol` in some component: what the test sees is what training did.
fn recover(wind: impl Fn(f64) -> [f64; 3] + Copy, model: PinnConfig, tol: f64) {
    let obs = profiles(wind);
    let s = Scaling::new(window());
    let cfg = TrainConfig::new(
        model.with_width(32).with_depth(3).with_use_time(false),
        LossConfig::new().with_lambda_turbulence(0.0),
    )
    .with_steps(300)
    .with_data_batch(512)
    .with_colloc_batch(512)
    .with_lr(5e-3)
    .with_lr_end(5e-4);
    let started = std::time::Instant::now();
    // The loss curve goes to a CSV and a PNG beside it.
    let dir = std::env::temp_dir().join(format!("pinn-test-{}-{tol}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("loss.csv");
    let trained = train(&obs, &s, &cfg, Some(&csv), false).unwrap();
    assert_eq!(
        std::fs::read_to_string(&csv).unwrap().lines().count(),
        1 + 300
    );
    assert_eq!(
        &std::fs::read(csv.with_extension("png")).unwrap()[1..4],
        b"PNG"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    let spec = GridSpec {
        horizontal: 4,
        levels: 10,
        t_step: 25.0,
    };
    let pts = grid_points(&s.window, &spec);
    let truth: Vec<WindNed<f64>> = pts
        .iter()
        .map(|p| WindNed::from_array(wind(p[2])))
        .collect();
    let sc = score(&predict(&trained.model, &s, &pts), &truth);
    let untrained = train(&obs, &s, &cfg.clone().with_steps(0), None, false).unwrap();
    let start = score(&predict(&untrained.model, &s, &pts), &truth);
    eprintln!(
        "recovered in {:.1} s: RMSE {:?} (start {:?})",
        started.elapsed().as_secs_f64(),
        sc.rmse,
        start.rmse
    );
    let worst_start = start.rmse.to_array().into_iter().fold(0.0, f64::max);
    assert!(
        worst_start > 5.0 * tol,
        "the start already fits: {:?}",
        start.rmse
    );
    for (c, rmse) in sc.rmse.to_array().into_iter().enumerate() {
        assert!(
            rmse < tol,
            "component {c}: RMSE {rmse} m/s over the grid (tolerance {tol})"
        );
    }
}

#[test]
fn the_network_alone_recovers_a_linear_shear() {
    // Divergence-free: horizontal winds vary with height only. The swarm climbs together, so
    // each height is seen at one time: with time as an input nothing pins U at other times
    // (measured: RMSE 0.20 m/s on U_N after 300 steps), so the steady model is the one that
    // must recover it. No mean branch: its least-squares start would fit a line exactly.
    let alone = PinnConfig::new().with_mean(None);
    recover(|z| [1.0 + 0.004 * z, -2.0 + 0.002 * z, 0.0], alone, 0.05);
}

#[test]
fn training_recovers_a_low_level_jet_the_cubic_start_cannot_fit() {
    // A jet near 250 m: the default cubic mean branch's least-squares start misses it, so the
    // network has to learn the rest.
    let jet = |z: f64| {
        let bump = |c: f64, w: f64| (-((z - c) / w).powi(2)).exp();
        [
            2.0 + 3.0 * bump(250.0, 60.0),
            -1.0 + 1.5 * bump(330.0, 70.0),
            0.0,
        ]
    };
    recover(jet, PinnConfig::new(), 0.1);
}

#[test]
fn an_lbfgs_finish_lowers_its_fixed_batch_loss_with_the_turbulence_prior() {
    let wind = |z: f64| [1.0 + 0.004 * z, -2.0 + 0.002 * z, 0.0];
    let obs = profiles(wind);
    let s = Scaling::new(window());
    let cfg = TrainConfig::new(
        PinnConfig::new()
            .with_width(16)
            .with_depth(2)
            .with_use_time(false)
            .with_mean(Some(MeanBranch::Mlp {
                width: 16,
                depth: 2,
            })),
        LossConfig::new().with_lambda_turbulence(1.0),
    )
    .with_steps(100)
    .with_data_batch(256)
    .with_colloc_batch(256)
    .with_lr(5e-3)
    .with_lbfgs_iters(20);
    let dir = std::env::temp_dir().join(format!("pinn-lbfgs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("loss.csv");
    let trained = train(&obs, &s, &cfg, Some(&csv), false).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.iter().filter(|r| r[1] == "adam").count(), 100);
    let lbfgs: Vec<f64> = rows
        .iter()
        .filter(|r| r[1] == "lbfgs")
        .map(|r| r[3].parse().unwrap())
        .collect();
    assert!(lbfgs.len() >= 2, "{} L-BFGS evaluations", lbfgs.len());
    let (first, last) = (lbfgs[0], lbfgs[lbfgs.len() - 1]);
    assert!(last < first, "L-BFGS total loss {first} -> {last}");
    // The turbulence term is logged and the prior holds the field near the profile.
    let turbulence: f64 = rows.last().unwrap()[8].parse().unwrap();
    assert!(turbulence > 0.0 && turbulence.is_finite(), "{turbulence}");
    let pts = grid_points(
        &s.window,
        &GridSpec {
            horizontal: 4,
            levels: 10,
            t_step: 25.0,
        },
    );
    let truth: Vec<WindNed<f64>> = pts
        .iter()
        .map(|p| WindNed::from_array(wind(p[2])))
        .collect();
    let sc = score(&predict(&trained.model, &s, &pts), &truth);
    assert!(sc.rms_over_components < 0.2, "RMSE {:?}", sc.rmse);
}

/// The turbulence prior's job: where no vehicle flew, the field returns to the mean profile.
/// Five columns see the profile plus column offsets that average to zero (turbulence each
/// column sees alone); at the box's corners the reconstruction should be the profile.
#[test]
fn the_turbulence_prior_returns_the_field_to_the_profile_away_from_the_columns() {
    let base = |z: f64| [2.0 + 0.004 * z, -1.0, 0.0];
    let offsets = [0.0, 1.0, -1.0, 1.0, -1.0];
    let mut obs = profiles(base);
    for (i, o) in obs.iter_mut().enumerate() {
        // profiles() lists the five columns in turn, 501 samples each.
        o.wind.n += offsets[i / 501];
        o.truth = o.wind;
    }
    let s = Scaling::new(window());
    let corners: Vec<[f64; 4]> = [[-90.0, -90.0], [-90.0, 90.0], [90.0, -90.0], [90.0, 90.0]]
        .iter()
        .flat_map(|c| (1..10).map(move |k| [c[0], c[1], 50.0 * k as f64, 10.0 * k as f64]))
        .collect();
    let truth: Vec<WindNed<f64>> = corners
        .iter()
        .map(|p| WindNed::from_array(base(p[2])))
        .collect();
    // (MLP branch width, polynomial branch degree, prior weight).
    let corner_rmse = |mean_width: usize, mean_degree: usize, lambda: f64| {
        let mean = match (mean_width, mean_degree) {
            (0, 0) => None,
            (w, 0) => Some(MeanBranch::Mlp { width: w, depth: 2 }),
            (_, degree) => Some(MeanBranch::Legendre { degree }),
        };
        let cfg = TrainConfig::new(
            PinnConfig::new()
                .with_width(32)
                .with_depth(3)
                .with_mean(mean),
            LossConfig::new().with_lambda_turbulence(lambda),
        )
        .with_steps(300)
        .with_data_batch(512)
        .with_colloc_batch(512)
        .with_lr(5e-3)
        .with_lr_end(5e-4);
        let trained = train(&obs, &s, &cfg, None, false).unwrap();
        score(&predict(&trained.model, &s, &corners), &truth).rmse.n
    };
    // Each branch with and without the prior, from the same start: the cubic branch starts at
    // the observations' least-squares profile, which is already the corners' truth, so only
    // the change training makes (away from it without the prior) can show the prior at work.
    for (branch, width, degree) in [("MLP", 32, 0), ("cubic", 0, 3)] {
        let without = corner_rmse(width, degree, 0.0);
        let with_prior = corner_rmse(width, degree, 10.0);
        eprintln!(
            "U_N RMSE at the corners, {branch} branch: with the prior {with_prior:.3}, without {without:.3} m/s"
        );
        assert!(
            with_prior < 0.5 * without && with_prior < 0.3,
            "U_N RMSE at the corners, {branch} branch: with the prior {with_prior} m/s, without {without} m/s"
        );
    }
}
