//! The pictures: the field of a scene interpolated onto the pixels (water continuous to
//! the walls, air blank), the C = 0.5 contour where the salt is, and the PNG files.

mod common;

use common::{case_path, scratch};
use eisph::output::png::{self, raster};
use eisph::Scene;

fn scene(name: &str) -> Scene {
    let text = std::fs::read_to_string(case_path(name)).unwrap();
    let case: eisph::Case = serde_json::from_str(&text).unwrap();
    Scene::from_case(&case).unwrap()
}

/// Water at rest 0.1 m deep in a 0.1 x 0.15 m box (open top): a hydrostatic pressure given
/// to the particles reads within 0.5 % of its bottom value at the pixels under water (3 %
/// within 2h of the walls), the
/// water reaches the side walls and the floor, and the air a spacing above it is blank.
#[test]
fn hydrostatic_field_reads_its_pressure_and_air_is_blank() {
    let sc = scene("hydrostatic_free.json");
    let (rho, g, depth) = (1000.0, 9.81, 0.1);
    let p = |y: f64| rho * g * (depth - y);
    let (w, h) = png::field_size(&sc, 320);
    assert_eq!(
        (w, h),
        (213, 320),
        "a tall domain fits the width into the height"
    );
    let grid = png::field_grid(&sc, w, h, |i| p(sc.particles.y[i]));
    let dx = sc.params.dx;
    let (mut wet, mut dry) = (0, 0);
    for j in 0..grid.h {
        for i in 0..grid.w {
            let [x, y] = grid.centre(i, j);
            let v = grid.at(i, j);
            if y < depth - dx {
                // the mirror images across the walls hold the particles' pressure, not its
                // extrapolation: within 2h of the floor and side walls the picture reads up
                // to 3 % of the bottom pressure off, 0.5 % elsewhere
                let h2 = 2.0 * sc.particles.h[0];
                let near = y < h2 || x < h2 || x > 0.1 - h2;
                let tol = if near { 0.03 } else { 0.005 };
                assert!(
                    (v - p(y)).abs() < tol * p(0.0),
                    "({x:.4}, {y:.4}) reads {v}, against {}",
                    p(y)
                );
                wet += 1;
            } else if y > depth + dx {
                assert!(v.is_nan(), "air at ({x:.4}, {y:.4}) reads {v}");
                dry += 1;
            }
        }
    }
    assert!(
        wet > w * h / 2 && dry > w * h / 4,
        "{wet} wet, {dry} dry pixels"
    );
    // the corners on the floor are water: the particles are mirrored across the walls
    assert!(grid.at(0, h - 1).is_finite() && grid.at(w - 1, h - 1).is_finite());
}

/// Salt beside fresh water at x = 0.15 m (the porous lock exchange at its start): the
/// C = 0.5 contour runs down the step between the particle columns, within a fifth of a
/// lattice spacing of it, from the floor to the water's surface.
#[test]
fn salinity_contour_lies_on_the_step() {
    let sc = scene("lock_exchange.json");
    let (w, h) = png::field_size(&sc, 640);
    let grid = png::field_grid(&sc, w, h, |i| sc.particles.c[i]);
    let segs = raster::contour(&grid, 0.5);
    assert!(!segs.is_empty());
    let spacing = sc.materials.lattice_at([0.1, 0.05])[0];
    // the step lies midway between the last salt column and the first fresh one
    let pt = &sc.particles;
    let xs = |salt: bool| {
        (0..pt.len())
            .filter(move |&i| (pt.c[i] > 0.5) == salt)
            .map(|i| pt.x[i])
    };
    let step = 0.5 * (xs(true).fold(f64::MIN, f64::max) + xs(false).fold(f64::MAX, f64::min));
    assert!((step - 0.15).abs() < spacing, "the step at {step}");
    let (mut ylo, mut yhi) = (f64::INFINITY, f64::NEG_INFINITY);
    let surface = 0.096;
    for s in &segs {
        for q in s {
            // within a fifth of a spacing under water, 0.4 of one in the top row, where
            // the kernel sums are cut by the surface
            let tol = if q[1] < surface - spacing { 0.2 } else { 0.4 } * spacing;
            assert!(
                (q[0] - step).abs() < tol,
                "contour point ({:.4}, {:.4}) is off the step at {step:.4} m",
                q[0],
                q[1]
            );
            ylo = ylo.min(q[1]);
            yhi = yhi.max(q[1]);
        }
    }
    assert!(
        ylo < 0.005 && yhi > 0.09 && yhi < 0.1,
        "from {ylo} to {yhi}"
    );
    // salt reads 1 left of the step, fresh 0 right of it
    assert!(grid.at_point(0.05, 0.05).unwrap() > 0.99);
    assert!(grid.at_point(0.25, 0.05).unwrap() < 0.01);
}

/// The pictures are PNGs of the field's size and more (axes, colour bar), with colours of
/// the map in them and white air; a plot with markers, a gap and tiny values is a PNG too.
#[test]
fn pictures_and_plots_are_pngs() {
    let dir = scratch("pictures", "png");
    let sc = scene("lock_exchange.json");
    let f = dir.join("salinity_0000.png");
    png::write_salinity(&f, &sc, 480).unwrap();
    png::write_pressure(&dir.join("pressure_0000.png"), &sc, 480).unwrap();
    let img = image::open(&f).unwrap().to_rgb8();
    let (w, h) = png::field_size(&sc, 480);
    assert!(img.width() as usize > w + 100 && img.height() as usize > h + 60);
    let salt = png::colour(1.0);
    let fresh = png::colour(0.0);
    let count = |c: [u8; 3]| img.pixels().filter(|p| p.0 == c).count();
    assert!(count(salt) > w * h / 4, "salt pixels");
    assert!(count(fresh) > w * h / 4, "fresh pixels");
    assert!(count([255, 255, 255]) > w * h / 10, "white pixels");

    let p = dir.join("plot.png");
    png::write_plot(
        &p,
        "a title",
        "recharge (m/s)",
        "depth (m)",
        &[
            png::Series {
                label: "with markers",
                points: vec![(0.0, 1e-7), (1e-6, 2e-7), (f64::NAN, 0.0), (3e-6, 5e-7)],
                colour: [200, 30, 30],
                markers: true,
            },
            png::Series {
                label: "empty",
                points: vec![],
                colour: [30, 30, 200],
                markers: false,
            },
        ],
    )
    .unwrap();
    let img = image::open(&p).unwrap().to_rgb8();
    assert!(img.pixels().filter(|q| q.0 == [200, 30, 30]).count() > 100);
}
