//! Where each estimate belongs in time: the one alignment of every replay output.
//!
//! Each estimate is placed at the sample it is for. The network's answer after frame k is for
//! sample k + 1: it is trained on the paper's label at t_i + L, the sample after its window
//! (the blob's `Label::target_offset`). The drag inversion of frame k (`physics`, and any
//! answer the core gives from it) is for sample k itself. So sample j carries the network's
//! answer after frame j - 1 where the network gave one, and otherwise the core's own physics
//! answer for frame j; its `physics` and `physics_sigma` are always frame j's. Replay output
//! files, the main job's scores, the trainer's tables, pinn's observations and the figures
//! all go through [`estimate_for_sample`].

use estimator_core::{Estimate, Source, Status, WindNed};

/// The estimate for sample j from the core's answers after frames j - 1 (`before`; `None` at
/// the first frame of a vehicle or after a gap) and j (`now`).
///
/// - `before` came from the network: it is the estimate for j.
/// - Otherwise, where `now` is a physics (or held) answer, it is the core's own estimate for j.
/// - Otherwise (`now` is the network's first answer after a warm-up or a fallback, which is
///   for j + 1), the drag inversion of frame j answers, flagged with the reason the network
///   had no answer for j (`before`'s flags, [`Status::WARMING_UP`] at a start), or a zero
///   wind flagged [`Status::HELD`] where frame j could not be inverted.
pub fn estimate_for_sample(before: Option<&Estimate>, now: &Estimate) -> Estimate {
    match before {
        Some(b) if b.source == Source::Network => Estimate {
            wind: b.wind,
            status: b.status,
            source: Source::Network,
            physics: now.physics,
            physics_sigma: now.physics_sigma,
        },
        _ if now.source != Source::Network => *now,
        _ => {
            let finite = now.physics.to_array().iter().all(|v| v.is_finite());
            let mut status = before.map_or(Status::WARMING_UP, |b| b.status);
            if now.status.contains(Status::LOW_AIRSPEED) {
                status |= Status::LOW_AIRSPEED;
            }
            if !finite {
                status |= Status::HELD;
            }
            Estimate {
                wind: if finite {
                    now.physics
                } else {
                    WindNed::new(0.0, 0.0, 0.0)
                },
                status,
                source: if finite {
                    Source::Physics
                } else {
                    Source::Held
                },
                physics: now.physics,
                physics_sigma: now.physics_sigma,
            }
        }
    }
}

/// Aligns one vehicle's answers in the order its frames were pushed; `reset[j]` is true where
/// the estimator was reset before frame j (its first frame, and every frame after a gap).
pub fn align_vehicle(answers: &[Estimate], reset: &[bool]) -> Vec<Estimate> {
    answers
        .iter()
        .enumerate()
        .map(|(j, now)| {
            let fresh = j == 0 || reset.get(j).copied().unwrap_or(false);
            estimate_for_sample((!fresh).then(|| &answers[j - 1]), now)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn answer(k: f32, source: Source, status: Status) -> Estimate {
        Estimate {
            wind: WindNed::new(k, 10.0 + k, 20.0 + k),
            status,
            source,
            physics: WindNed::new(-k, -k, -k),
            physics_sigma: WindNed::new(0.1, 0.1, 0.1),
        }
    }

    #[test]
    fn a_network_estimate_moves_one_sample_later_and_the_physics_stays() {
        let net = |k| answer(k as f32, Source::Network, Status::empty());
        let answers: Vec<Estimate> = (0..4).map(net).collect();
        let got = align_vehicle(&answers, &[true, false, true, false]);
        // Sample 1 gets the estimate made after frame 0, and frame 1's own inversion.
        assert_eq!(got[1].wind, answers[0].wind);
        assert_eq!(got[1].physics, answers[1].physics);
        assert_eq!(got[3].wind, answers[2].wind);
        // At a start and after a reset no network estimate is for sample j: the inversion of
        // frame j answers, flagged warming up.
        for j in [0, 2] {
            assert_eq!(got[j].wind, answers[j].physics);
            assert_eq!(got[j].source, Source::Physics);
            assert!(got[j].status.contains(Status::WARMING_UP));
        }
    }

    #[test]
    fn a_physics_answer_is_for_its_own_frame() {
        let fallback = Status::FALLBACK_USED | Status::OUTSIDE_TRAINING_ENVELOPE;
        let answers = [
            answer(0.0, Source::Network, Status::empty()),
            answer(1.0, Source::Physics, fallback),
            answer(2.0, Source::Physics, fallback),
            answer(3.0, Source::Network, Status::empty()),
            answer(4.0, Source::Network, Status::empty()),
        ];
        let got = align_vehicle(&answers, &[true, false, false, false, false]);
        // Sample 1: the network's answer after frame 0 (for 1) wins over frame 1's fallback.
        assert_eq!(
            (got[1].wind, got[1].source),
            (answers[0].wind, Source::Network)
        );
        // Sample 2: the core's own fallback for frame 2, flags and all.
        assert_eq!(got[2], answers[2]);
        // Sample 3: the network's first answer after the fallback is for 4; frame 3's
        // inversion answers, with the reason the network had none for 3.
        assert_eq!(got[3].wind, answers[3].physics);
        assert_eq!((got[3].source, got[3].status), (Source::Physics, fallback));
        assert_eq!(got[4].wind, answers[3].wind);
    }

    #[test]
    fn a_frame_that_could_not_be_inverted_is_held() {
        let mut a = answer(1.0, Source::Network, Status::empty());
        a.physics = WindNed::new(f32::NAN, f32::NAN, f32::NAN);
        let got = estimate_for_sample(None, &a);
        assert_eq!(got.source, Source::Held);
        assert!(got.status.contains(Status::HELD | Status::WARMING_UP));
        assert_eq!(got.wind, WindNed::new(0.0, 0.0, 0.0));
    }
}
