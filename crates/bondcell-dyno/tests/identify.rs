//! Identification of the cell machine from a noisy UDDS log of the model
//! with known parameters: J_cell within 1 %, the loss within 5 %.

use bondcell_cycles::StandardCycle;
use bondcell_dyno::{identify, CellPlant, DriveLog, LossCurve, SyntheticDrive};

fn check(truth: CellPlant) -> bondcell_dyno::Identification {
    let log = SyntheticDrive::new(truth, StandardCycle::Udds.load())
        .generate()
        .unwrap();
    // Through the CSV, as a user's file would come.
    let log = DriveLog::parse(&log.to_csv()).unwrap();
    let id = identify(&log, 2.0).unwrap();
    let j = id.inertia;
    eprintln!(
        "J {:.5} ± {:.5} (truth {}); c0 {:.4} ± {:.4}, c1 {:.5} ± {:.5}, c2 {:.6} ± {:.6}; {} windows, rms {:.4} N·m·s",
        j.value, j.half_width, truth.inertia, id.constant.value, id.constant.half_width,
        id.viscous.value, id.viscous.half_width, id.quadratic.value, id.quadratic.half_width,
        id.windows, id.rms_residual
    );
    assert!(
        (j.value / truth.inertia - 1.0).abs() < 0.01,
        "J = {}",
        j.value
    );
    // The 95 % interval covers the truth (within two half-widths: one draw).
    assert!(
        (j.value - truth.inertia).abs() < 2.0 * j.half_width,
        "{j:?}"
    );
    // The loss curve within 5 % from a tenth of the top speed up.
    let (_, top) = id.speed_range;
    let mut worst: f64 = 0.0;
    for i in 1..=20 {
        let w = top * (0.1 + 0.9 * i as f64 / 20.0);
        let l = id.loss_at(w);
        let t = truth.loss.torque(w);
        worst = worst.max((l.value / t - 1.0).abs());
        assert!(
            (l.value - t).abs() < 3.0 * l.half_width.max(1e-3),
            "{w} rad/s: {l:?} vs {t}"
        );
    }
    eprintln!("worst loss error {:.3} %", 100.0 * worst);
    assert!(worst < 0.05, "{worst}");
    id
}

#[test]
fn the_paper_cell_is_identified_from_a_noisy_udds_log() {
    // cells/paper_cell.toml (Table II): J = 0.252 kg·m², R1cell = 1.2 N·m·s/rad,
    // a viscous loss only.
    let r_w = bondcell_spec::paper_hev().body.wheel_radius;
    let truth = CellPlant::of_spec(&bondcell_spec::paper_cell(), r_w);
    assert_eq!((truth.loss.constant, truth.loss.quadratic), (0.0, 0.0));
    let id = check(truth);
    assert!(id.constant.value.abs() < id.constant.half_width * 3.0);
}

#[test]
fn a_cell_with_friction_and_windage_is_identified_term_by_term() {
    // Table II's cell with a friction and a windage term added.
    let truth = CellPlant {
        inertia: bondcell_spec::paper_cell().machine.inertia,
        loss: LossCurve {
            constant: 2.0,
            viscous: 1.2,
            quadratic: 0.004,
        },
    };
    let id = check(truth);
    for (e, t) in [(id.constant, 2.0), (id.viscous, 1.2), (id.quadratic, 0.004)] {
        assert!((e.value / t - 1.0).abs() < 0.05, "{e:?} vs {t}");
    }
}

#[test]
fn a_bad_drive_log_names_its_line() {
    let e = DriveLog::parse("t,torque_nm,speed_rad_s\n0,1,2\n0.01,x,2\n").unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 3: `torque_nm` is `x`, not a finite number"
    );
    let e = DriveLog::parse("t,torque_nm,speed_rad_s\n0,1,2\n0,1,2\n").unwrap_err();
    assert!(e.to_string().starts_with("line 3: time 0 s"), "{e}");
    let short = DriveLog::parse("t,torque_nm,speed_rad_s\n0,1,2\n0.01,1,2\n").unwrap();
    assert!(identify(&short, 2.0).is_err());
}
