//! The span scale of a flyer (src/scene/scale.rs) is a geometric similarity of the wings: every
//! wing point moves to s times its distance from the shoulder, the mass stays, and in the same
//! airflow the scaled wing bends to the same shape and carries s² times the force and s³ times
//! the moment about the shoulder. The mass scale changes masses and inertias only.

mod aero_support;

use std::path::Path;

use aero_support::set_joint;
use nalgebra::Vector3;
use wingfarm::aero::{AeroForces, Wind};
use wingfarm::reference::{Mechanism, forces_at};
use wingfarm::scene::scale::{mass_scaled, span_scaled, wing_bodies};
use wingfarm::scene::{Flyer, load_flyer};

fn eagle() -> Flyer {
    load_flyer(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/birds/eagle.toml")).unwrap()
}

/// A wing pose away from the neutral one (both wings, so the left/right bookkeeping is tested).
fn pose(f: &Flyer) -> Vec<f64> {
    let m = &f.model;
    let mut q = m.neutral_q();
    for (side, sign) in [("l", 1.0), ("r", -1.0)] {
        set_joint(
            m,
            &mut q,
            &format!("shoulder_{side}_dihedral"),
            0.4 * sign,
            false,
        );
        set_joint(
            m,
            &mut q,
            &format!("shoulder_{side}_sweep"),
            -0.2 * sign,
            false,
        );
        set_joint(m, &mut q, &format!("shoulder_{side}_twist"), 0.1, false);
        set_joint(m, &mut q, &format!("elbow_{side}_bend"), -0.3 * sign, false);
        set_joint(m, &mut q, &format!("wrist_{side}_bend"), 0.25 * sign, false);
    }
    q
}

#[test]
fn the_wings_are_the_feathered_subtrees_of_the_root() {
    let f = eagle();
    let wing = wing_bodies(&f).unwrap();
    for (b, &w) in f.model.bodies.iter().zip(&wing) {
        let expect = ["humerus", "forearm1", "forearm2", "hand"]
            .iter()
            .any(|p| b.link.starts_with(p));
        assert_eq!(w, expect, "{}", b.name);
    }
}

#[test]
fn span_scale_moves_every_wing_point_to_s_times_its_distance_from_the_shoulder() {
    let s = 1.3;
    let (f1, fs) = (eagle(), span_scaled(&eagle(), s).unwrap());
    assert_eq!(f1.model.total_mass(), fs.model.total_mass());
    let wing = wing_bodies(&f1).unwrap();
    let q = pose(&f1);
    let v = vec![0.0; f1.model.nv];
    let a1 = AeroForces::<f64>::new(&f1.model, f1.aero.as_ref().unwrap()).unwrap();
    let as_ = AeroForces::<f64>::new(&fs.model, fs.aero.as_ref().unwrap()).unwrap();
    let (m1, ms) = (Mechanism::new(&f1.model), Mechanism::new(&fs.model));
    let (_, _, k1) = forces_at(&mut a1.clone(), &m1, 0.0, &q, &v);
    let (_, _, ks) = forces_at(&mut as_.clone(), &ms, 0.0, &q, &v);
    // The shoulder of body i: the world origin of its wing's first body.
    let shoulder = |i: usize| {
        let mut j = i;
        while let Some(p) = f1.model.bodies[j].parent
            && wing[p]
        {
            j = p;
        }
        k1.world_pos[j]
    };
    let close = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm() <= 1e-12 * (1.0 + b.norm());
    for i in 0..f1.model.bodies.len() {
        if !wing[i] {
            assert!(close(ks.world_pos[i], k1.world_pos[i]), "body {i} moved");
            continue;
        }
        let sh = shoulder(i);
        let want = sh + (k1.world_pos[i] - sh) * s;
        assert!(close(ks.world_pos[i], want), "body {i} origin");
        let com = |k: &wingfarm::reference::Kinematics<f64>, m: &Mechanism<f64>| {
            k.point_world(i, &m.bodies[i].com)
        };
        assert!(
            close(com(&ks, &ms), sh + (com(&k1, &m1) - sh) * s),
            "body {i} com"
        );
    }
    let (ff1, ffs) = (&a1.model.feathers.feathers, &as_.model.feathers.feathers);
    assert_eq!(ff1.len(), ffs.len());
    for (a, b) in ff1.iter().zip(ffs) {
        let (r1, rs) = (
            k1.point_world(a.body, &a.root),
            ks.point_world(b.body, &b.root),
        );
        if wing[a.body] {
            let sh = shoulder(a.body);
            assert!(close(rs, sh + (r1 - sh) * s), "feather root");
            assert!((b.length - a.length * s).abs() < 1e-12);
        } else {
            assert!(
                close(rs, r1) && b.length == a.length,
                "a tail feather changed"
            );
        }
    }
}

#[test]
fn in_the_same_airflow_the_scaled_wing_carries_s_squared_the_force() {
    let s = 0.8;
    let (f1, fs) = (eagle(), span_scaled(&eagle(), s).unwrap());
    let wing = wing_bodies(&f1).unwrap();
    let q = pose(&f1);
    let v = vec![0.0; f1.model.nv];
    // Air from ahead and slightly below, as in a glide at 12 m/s; the bird at rest in it.
    let wind = Wind::uniform(Vector3::new(-12.0, 0.0, 1.5));
    // Per wing (by its first body): Σ force and Σ moment about its shoulder; the other bodies'
    // Σ force; the bends — at the feathers' bend and twist fixed point.
    let loads = |f: &Flyer| {
        let mut aero = AeroForces::<f64>::new(&f.model, f.aero.as_ref().unwrap()).unwrap();
        aero.model.wind = wind.clone();
        let mech = Mechanism::new(&f.model);
        for _ in 0..3000 {
            forces_at(&mut aero, &mech, 0.0, &q, &v);
            aero.update_feathers(1e-3);
        }
        let (_, fext, kin) = forces_at(&mut aero, &mech, 0.0, &q, &v);
        let mut wings: Vec<(usize, Vector3<f64>, Vector3<f64>)> = Vec::new();
        let mut other = Vector3::zeros();
        for (i, bf) in fext.iter().enumerate() {
            if !wing[i] {
                other += bf.force;
                continue;
            }
            let mut j = i;
            while let Some(p) = f.model.bodies[j].parent
                && wing[p]
            {
                j = p;
            }
            let arm = kin.point_world(i, &mech.bodies[i].com) - kin.world_pos[j];
            let moment = bf.torque + arm.cross(&bf.force);
            match wings.iter_mut().find(|w| w.0 == j) {
                Some(w) => {
                    w.1 += bf.force;
                    w.2 += moment;
                }
                None => wings.push((j, bf.force, moment)),
            }
        }
        (wings, other, aero.feather_state.bend.clone())
    };
    let (w_1, o_1, bend_1) = loads(&f1);
    let (w_s, o_s, bend_s) = loads(&fs);
    assert_eq!(w_1.len(), 2, "two wings");
    let rel = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm() / b.norm();
    for ((j, f_1, m_1), (k, f_s, m_s)) in w_1.iter().zip(&w_s) {
        assert_eq!(j, k);
        assert!(f_1.norm() > 1.0, "the wing carries a load: {f_1}");
        assert!(
            rel(*f_s, f_1 * s * s) < 1e-9,
            "force {f_s} vs {}",
            f_1 * s * s
        );
        assert!(
            rel(*m_s, m_1 * s.powi(3)) < 1e-9,
            "moment {m_s} vs {}",
            m_1 * s.powi(3)
        );
    }
    assert!(
        rel(o_s, o_1) < 1e-12,
        "the tail's load changed: {o_s} vs {o_1}"
    );
    for (a, b) in bend_s.iter().zip(&bend_1) {
        assert!((a - b).abs() < 1e-9, "bend {a} vs {b}");
    }
}

#[test]
fn mass_scale_multiplies_masses_and_inertias_only() {
    let f = eagle();
    let g = mass_scaled(&f, 1.5);
    assert!((g.model.total_mass() - 1.5 * f.model.total_mass()).abs() < 1e-12);
    for (a, b) in f.model.bodies.iter().zip(&g.model.bodies) {
        assert_eq!(a.origin_pos, b.origin_pos);
        assert_eq!(a.com, b.com);
        assert!((b.inertia - a.inertia * 1.5).norm() < 1e-15);
    }
    assert_eq!(f.aero, g.aero);
    assert_ne!(
        f.model.name, g.model.name,
        "named apart for the kernel cache"
    );
}

#[test]
fn a_flyer_without_wing_feathers_cannot_be_span_scaled() {
    let mut f = eagle();
    f.aero = None;
    let e = span_scaled(&f, 1.2).unwrap_err().to_string();
    assert!(e.contains("primary or secondary feathers"), "{e}");
}
