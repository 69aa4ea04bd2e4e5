//! [`Evaluator`] keeps the terms that change once a day between calls: its results must be bit
//! for bit those of a fresh [`evaluate`], whatever it evaluated before (a stale kept term would
//! show as a difference after the day, F10.7, Ap or a switch changes).

use adcs_nrlmsise00::{ApHistory, Evaluator, Input, Output, Species, Switches, evaluate};

/// Every output value, as bits (so that −0.0 and 0.0, or two NaNs, are told apart).
fn bits(out: &Output) -> Vec<u64> {
    let mut v: Vec<u64> = Species::ALL
        .iter()
        .map(|&s| out.number_density_m3(s).to_bits())
        .collect();
    v.extend(
        [
            out.rho_kg_m3(),
            out.rho_without_anomalous_o_kg_m3(),
            out.t_exo_k(),
            out.t_alt_k(),
        ]
        .map(f64::to_bits),
    );
    v
}

/// Switch sets that reach every branch the kept terms depend on: the defaults, the 3-hour Ap
/// history, cross terms only (2) for the F10.7 and seasonal switches, UT/longitude off.
fn switch_sets() -> Vec<Switches> {
    let mut sets = vec![Switches::default(), Switches::with_ap_history()];
    let mut cross = Switches::default();
    for i in [1, 3, 4, 5, 6] {
        cross.set(i, 2).unwrap();
    }
    sets.push(cross);
    let mut no_lon = Switches::default();
    no_lon.set(10, 0).unwrap();
    sets.push(no_lon);
    let mut no_ap = Switches::default();
    no_ap.set(9, 0).unwrap();
    sets.push(no_ap);
    sets
}

#[test]
fn the_evaluator_gives_the_bits_of_a_fresh_evaluation_after_any_history() {
    let history = ApHistory::from_array([15.0, 20.0, 7.0, 3.0, 40.0, 12.0, 9.0]);
    let mut inputs = Vec::new();
    // Along a day boundary (doy 172 → 173), with changes of F10.7, F10.7A and Ap on the way,
    // at altitudes from the troposphere (every branch of gtd7) to the exosphere.
    for (doy, f107, f107a, ap) in [
        (172, 150.0, 150.0, 4.0),
        (172, 150.0, 150.0, 4.0),
        (173, 150.0, 150.0, 4.0),
        (173, 70.0, 150.0, 4.0),
        (173, 70.0, 90.0, 4.0),
        (173, 70.0, 90.0, 35.0),
        (1, 250.0, 200.0, 0.0),
        (366, 250.0, 200.0, 0.0),
    ] {
        for (j, alt_km) in [500.0, 10.0, 50.0, 80.0, 150.0, 250.0, 400.0, 1000.0]
            .into_iter()
            .enumerate()
        {
            let ut_s = 3_600.0 * j as f64 + 17.0;
            let lat = -80.0 + 23.0 * j as f64;
            let lon = -170.0 + 47.0 * j as f64;
            let mut input = Input::new(doy, ut_s, alt_km, lat, lon, f107a, f107, ap);
            input.ap_history = Some(history);
            inputs.push(input);
        }
    }
    let sets = switch_sets();
    let mut evaluator = Evaluator::new();
    let mut compared = 0;
    // The switches change between calls too: in blocks, and on every call.
    for (i, input) in inputs.iter().enumerate() {
        for (k, switches) in sets.iter().enumerate() {
            let interleaved = &sets[(i + k) % sets.len()];
            for s in [switches, interleaved] {
                let kept = evaluator.evaluate(input, s).unwrap();
                let fresh = evaluate(input, s).unwrap();
                assert_eq!(
                    bits(&kept),
                    bits(&fresh),
                    "input {i} {input:?}, switches {s:?}"
                );
                compared += 1;
            }
        }
    }
    assert_eq!(compared, inputs.len() * sets.len() * 2);
}

/// An invalid input is refused by the evaluator as by [`evaluate`], and leaves it usable.
#[test]
fn the_evaluator_refuses_what_evaluate_refuses_and_recovers() {
    let mut evaluator = Evaluator::new();
    let good = Input::new(172, 29_000.0, 400.0, 60.0, -70.0, 150.0, 150.0, 4.0);
    let mut bad = good;
    bad.doy = 0;
    let s = Switches::default();
    assert_eq!(evaluator.evaluate(&bad, &s), evaluate(&bad, &s));
    assert!(evaluator.evaluate(&bad, &s).is_err());
    assert_eq!(
        bits(&evaluator.evaluate(&good, &s).unwrap()),
        bits(&evaluate(&good, &s).unwrap())
    );
}
