//! The QP solver's contract at its edges: settings validation, typed input
//! errors naming the bad value, statuses for non-convex and contradictory
//! problems, multiplier signs, fixed rows, warm-start bookkeeping and the
//! documented worst-case cost.
use walkmimic_core::qp::{
    Constraint, Field, InputError, Problem, Settings, SettingsError, Side, Size, Status, Workspace,
    worst_case_flops,
};

type P = Problem<4, 2, 3>;
type W = Workspace<4, 2, 3>;

/// min ½‖x‖² - 1ᵀx - ... a small well-posed problem.
fn base() -> Box<P> {
    let mut p = Box::new(P::new());
    p.n = 3;
    for i in 0..3 {
        p.h[i][i] = 2.0;
        p.f[i] = -4.0;
    }
    p.h[1][0] = 0.5;
    p.h[0][1] = 0.5;
    p
}

#[test]
fn settings_validate_names_the_bad_field() {
    assert_eq!(Settings::default().validate(), Ok(()));
    let d = Settings::default();
    let cases = [
        (Settings { max_iter: 0, ..d }, SettingsError::MaxIter(0)),
        (Settings { max_stall: 0, ..d }, SettingsError::MaxStall(0)),
        (
            Settings {
                primal_tol: 0.0,
                ..d
            },
            SettingsError::PrimalTol(0.0),
        ),
        (
            Settings {
                dual_tol: -1.0,
                ..d
            },
            SettingsError::DualTol(-1.0),
        ),
        (
            Settings {
                dependence_tol: 1.0,
                ..d
            },
            SettingsError::DependenceTol(1.0),
        ),
        (Settings { pd_tol: 2.0, ..d }, SettingsError::PdTol(2.0)),
    ];
    let p = base();
    let mut ws = Box::new(W::new());
    for (s, e) in cases {
        assert_eq!(s.validate(), Err(e));
        assert!(!e.to_string().is_empty());
        assert_eq!(ws.solve(&p, &s).status, Status::InvalidSettings(e));
    }
    let nan = Settings {
        primal_tol: f64::NAN,
        ..d
    };
    assert!(matches!(nan.validate(), Err(SettingsError::PrimalTol(v)) if v.is_nan()));
}

#[test]
fn sizes_above_capacity_are_invalid_input() {
    let mut ws = Box::new(W::new());
    let s = Settings::default();
    let mut p = base();
    p.n = 5;
    assert_eq!(
        ws.solve(&p, &s).status,
        Status::InvalidInput(InputError::TooLarge {
            size: Size::Variables,
            value: 5,
            capacity: 4
        })
    );
    let mut p = base();
    p.me = 3;
    assert_eq!(
        ws.solve(&p, &s).status,
        Status::InvalidInput(InputError::TooLarge {
            size: Size::Equalities,
            value: 3,
            capacity: 2
        })
    );
    let mut p = base();
    p.mi = usize::MAX;
    assert!(matches!(
        ws.solve(&p, &s).status,
        Status::InvalidInput(InputError::TooLarge {
            size: Size::Rows,
            ..
        })
    ));
    assert!(ws.x().is_empty());
}

#[test]
fn non_finite_data_is_invalid_input_with_its_position() {
    let s = Settings::default();
    let mut ws = Box::new(W::new());
    let check =
        |p: &P, ws: &mut W, field: Field, row: usize, col: usize| match ws.solve(p, &s).status {
            Status::InvalidInput(InputError::NotFinite {
                field: f,
                row: r,
                col: c,
                ..
            }) => {
                assert_eq!((f, r, c), (field, row, col));
            }
            other => panic!("{field:?}: {other:?}"),
        };
    let mut p = base();
    p.h[2][1] = f64::NAN;
    check(&p, &mut ws, Field::H, 2, 1);
    let mut p = base();
    p.h[1][1] = f64::INFINITY;
    check(&p, &mut ws, Field::H, 1, 1);
    let mut p = base();
    p.f[2] = f64::NEG_INFINITY;
    check(&p, &mut ws, Field::F, 2, 0);
    let mut p = base();
    p.me = 1;
    p.a_eq[0][1] = f64::NAN;
    check(&p, &mut ws, Field::AEq, 0, 1);
    let mut p = base();
    p.me = 1;
    p.a_eq[0][0] = 1.0;
    p.b_eq[0] = f64::INFINITY;
    check(&p, &mut ws, Field::BEq, 0, 0);
    let mut p = base();
    p.mi = 2;
    p.a[1][2] = f64::NAN;
    check(&p, &mut ws, Field::A, 1, 2);
    let mut p = base();
    p.mi = 1;
    p.l[0] = f64::NAN;
    check(&p, &mut ws, Field::L, 0, 0);
    let mut p = base();
    p.mi = 1;
    p.u[0] = f64::NAN;
    check(&p, &mut ws, Field::U, 0, 0);
    let mut p = base();
    p.lb[1] = f64::NAN;
    check(&p, &mut ws, Field::Lb, 1, 0);
    let mut p = base();
    p.ub[2] = f64::NAN;
    check(&p, &mut ws, Field::Ub, 2, 0);
    // The upper triangle of H and entries beyond the sizes are not read.
    let mut p = base();
    p.h[0][2] = f64::NAN;
    p.f[3] = f64::NAN;
    p.a[2][0] = f64::NAN;
    assert_eq!(ws.solve(&p, &s).status, Status::Optimal);
}

#[test]
fn non_convex_and_contradictory_problems_get_their_status() {
    let s = Settings::default();
    let mut ws = Box::new(W::new());
    let mut p = base();
    p.h[2][2] = -1.0;
    assert_eq!(
        ws.solve(&p, &s).status,
        Status::NotPositiveDefinite { row: 2 }
    );
    let mut p = base();
    p.h[1][1] = 0.125; // = h10² / h00: singular
    assert!(matches!(
        ws.solve(&p, &s).status,
        Status::NotPositiveDefinite { row: 1 }
    ));
    let mut p = base();
    p.mi = 1;
    p.a[0][0] = 1.0;
    p.l[0] = 2.0;
    p.u[0] = 1.0;
    assert_eq!(ws.solve(&p, &s).status, Status::Infeasible);
    let mut p = base();
    p.lb[0] = 1.0;
    p.ub[0] = 0.0;
    assert_eq!(ws.solve(&p, &s).status, Status::Infeasible);
    let mut p = base();
    p.lb[0] = f64::INFINITY;
    assert_eq!(ws.solve(&p, &s).status, Status::Infeasible);
    // Inconsistent equalities: x0 = 1 and 2 x0 = 3.
    let mut p = base();
    p.me = 2;
    p.a_eq[0][0] = 1.0;
    p.b_eq[0] = 1.0;
    p.a_eq[1][0] = 2.0;
    p.b_eq[1] = 3.0;
    assert_eq!(ws.solve(&p, &s).status, Status::Infeasible);
    // Consistent duplicates are fine.
    p.b_eq[1] = 2.0;
    assert_eq!(ws.solve(&p, &s).status, Status::Optimal);
    assert!((ws.x()[0] - 1.0).abs() < 1e-12);
}

#[test]
fn empty_problem_is_optimal() {
    let p = Box::new(P::new());
    let mut ws = Box::new(W::new());
    let sol = ws.solve(&p, &Settings::default());
    assert_eq!(sol.status, Status::Optimal);
    assert_eq!(sol.objective, 0.0);
    assert!(ws.x().is_empty());
}

#[test]
fn multipliers_follow_the_kkt_sign_convention() {
    // min (x0-2)² + (x1-2)² + (x2-2)²  s.t.  x0 + x1 ≤ 1, x2 ≥ 3 (bound),
    // x0 - x1 = 0.
    let mut p = Box::new(P::new());
    p.n = 3;
    for i in 0..3 {
        p.h[i][i] = 2.0;
        p.f[i] = -4.0;
    }
    p.me = 1;
    p.a_eq[0][..3].copy_from_slice(&[1.0, -1.0, 0.0]);
    p.mi = 2;
    p.a[0][..3].copy_from_slice(&[1.0, 1.0, 0.0]);
    p.u[0] = 1.0;
    p.a[1][..3].copy_from_slice(&[0.0, 0.0, 1.0]);
    p.l[1] = -10.0;
    p.u[1] = 10.0;
    p.lb[2] = 3.0;
    let mut ws = Box::new(W::new());
    let sol = ws.solve(&p, &Settings::default());
    assert_eq!(sol.status, Status::Optimal);
    let x = ws.x();
    assert!((x[0] - 0.5).abs() < 1e-12 && (x[1] - 0.5).abs() < 1e-12 && (x[2] - 3.0).abs() < 1e-12);
    // H x + f + A_eqᵀ y_eq + Aᵀ y + y_b = 0: y_row0 = 3 (upper), y_b2 = -2 (lower).
    assert!((ws.y_rows()[0] - 3.0).abs() < 1e-12, "{:?}", ws.y_rows());
    assert_eq!(ws.y_rows()[1], 0.0);
    assert!(
        (ws.y_bounds()[2] + 2.0).abs() < 1e-12,
        "{:?}",
        ws.y_bounds()
    );
    assert!(ws.y_eq()[0].abs() < 1e-12);
    let set = ws.active_set();
    assert!(set.contains(&Constraint::Eq(0)));
    assert!(set.contains(&Constraint::Row(0, Side::Upper)));
    assert!(set.contains(&Constraint::Bound(2, Side::Lower)));
    assert_eq!(sol.active, 3);
    assert!((sol.objective - p.objective(x)).abs() < 1e-12);
}

#[test]
fn fixed_rows_and_bounds_are_equalities() {
    let mut p = base();
    p.mi = 1;
    p.a[0][..3].copy_from_slice(&[1.0, 1.0, 1.0]);
    p.l[0] = 0.5;
    p.u[0] = 0.5;
    p.lb[1] = -0.25;
    p.ub[1] = -0.25;
    let mut ws = Box::new(W::new());
    assert_eq!(ws.solve(&p, &Settings::default()).status, Status::Optimal);
    let x = ws.x();
    assert!((x[0] + x[1] + x[2] - 0.5).abs() < 1e-12 && (x[1] + 0.25).abs() < 1e-12);
    assert!(ws.active_set().contains(&Constraint::Row(0, Side::Both)));
    assert!(ws.active_set().contains(&Constraint::Bound(1, Side::Both)));
}

#[test]
fn warm_start_is_kept_and_can_be_cleared() {
    let mut p = base();
    for j in 0..3 {
        p.ub[j] = 1.0;
    }
    let mut ws = Box::new(W::new());
    let s = Settings::default();
    let cold = ws.solve(&p, &s);
    assert_eq!(cold.status, Status::Optimal);
    assert!(cold.iterations >= 3, "{cold:?}");
    let warm = ws.solve(&p, &s);
    assert_eq!(warm.iterations, 0, "the previous working set is optimal");
    ws.clear_warm_start();
    assert_eq!(ws.solve(&p, &s).iterations, cold.iterations);
    let no_warm = Settings {
        warm_start: false,
        ..s
    };
    assert_eq!(ws.solve(&p, &no_warm).iterations, cold.iterations);
    // A warm set that no longer fits the sizes is ignored, not trusted.
    ws.solve(&p, &s);
    let mut small = base();
    small.n = 1;
    assert_eq!(ws.solve(&small, &s).status, Status::Optimal);
    assert!((ws.x()[0] - 2.0).abs() < 1e-12);
}

#[test]
fn worst_case_cost_is_documented_and_grows_with_the_sizes() {
    let s = Settings::default();
    let ctrl = worst_case_flops(18, 14, 10, s.max_iter);
    assert!(ctrl > worst_case_flops(18, 14, 10, 1));
    assert!(worst_case_flops(50, 0, 100, 1) > worst_case_flops(18, 14, 10, 1));
    eprintln!(
        "controller sizes (18, 14, 10) at the default cap {}: {ctrl} flops",
        s.max_iter
    );
    // One iteration costs O(n² + n·mi): the cap multiplies that.
    let per_iter = worst_case_flops(18, 14, 10, 2) - worst_case_flops(18, 14, 10, 1);
    assert!(per_iter > 18 * 18 && per_iter < 50 * 18 * 18, "{per_iter}");
}

#[test]
fn workspace_sizes_are_as_documented() {
    let ctrl = std::mem::size_of::<Workspace<18, 14, 10>>();
    let big = std::mem::size_of::<Workspace<50, 50, 100>>();
    eprintln!("Workspace<18,14,10>: {ctrl} B, Workspace<50,50,100>: {big} B");
    assert!(ctrl < 20_000, "{ctrl}");
    assert!(big < 160_000, "{big}");
}
