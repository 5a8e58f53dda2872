//! Forward mapping (thesis Sect. 5.1.1, Fig 5.2(a)): a template image cast from the
//! intermediate sphere or cylinder on IOS against the f64 twin (the same rays); the wrong
//! axis in the twin fails; the template and `texture-2d`'s backward mapping line up (a
//! checker painted through the same surface shows the same pattern in texture space as the
//! checker itself); OOP and IOM refuse a template by key.

mod common;
use common::*;
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene};

fn scene(template: &str, class: &str, extra: &str) -> Scene {
    let text = format!(
        "technique = \"ios\"\nclassification = \"{class}\"\nsamples = 128\niso = 0.4\ntf = \"bucky\"\n\
         [dataset]\nkind = \"bucky\"\nsize = 32\n[viewport]\nwidth = 64\nheight = 32\n\
         [camera.template]\n{template}\n{extra}"
    );
    parse(&text, "template test", None, &[]).unwrap_or_else(|e| panic!("{e}"))
}

const TEMPLATES: &[&str] = &[
    "mapping = \"sphere\"",
    "mapping = \"cylinder\"\naxis = \"z\"",
    "mapping = \"sphere\"\naxis = \"x\"\ncentre = [0.05, 0.0, -0.1]",
];

#[test]
fn templates_match_the_twin_and_the_wrong_axis_fails() {
    with_gpu(|ctx, sh| {
        for t in TEMPLATES {
            for class in ["iso", "post"] {
                let s = scene(t, class, "");
                let tol = effect_tolerance(class);
                let e = check_against_reference(ctx, sh, &s, tol, 0.2);
                eprintln!("{t} {class}: {e}");
            }
            let s = scene(t, "iso", "");
            let gpu = gpu_render(ctx, sh, &s, &Prepared::new(&s).unwrap());
            let mut wrong = s.clone();
            let tpl = wrong.camera.template.as_mut().unwrap();
            tpl.axis = if tpl.axis == voltex::scene::template::Axis::Y {
                voltex::scene::template::Axis::X
            } else {
                voltex::scene::template::Axis::Y
            };
            let e = gpu.image.error(&reference(&wrong, &Prepared::new(&wrong).unwrap()), VISIBLE);
            let tol = effect_tolerance("iso");
            assert!(e.rmse > tol.rmse || e.pct_over > tol.pct_over, "the wrong axis passed ({t}): {e}");
        }
    });
}

/// A checker painted through the template's own surface: in texture space every hit shows
/// the checker's colour at its pixel's (u, v), so the template, unlit (post, opaque TF
/// replaced by the texture), is the checker wherever a surface was hit.
#[test]
fn the_template_lines_up_with_backward_mapping() {
    with_gpu(|ctx, sh| {
        for t in TEMPLATES {
            let centre = t.lines().find(|l| l.starts_with("centre")).unwrap_or("");
            let effect = format!(
                "[[effects]]\nkind = \"texture-2d\"\nsource = \"checker\"\nchecks = 8.0\ncolor_a = [1.0, 1.0, 1.0]\n\
                 color_b = [0.0, 0.0, 0.0]\n{}\n{}\n{centre}\n",
                t.lines().find(|l| l.starts_with("mapping")).unwrap(),
                t.lines().find(|l| l.starts_with("axis")).unwrap_or("axis = \"y\""),
            );
            let s = scene(t, "iso", &format!("[light]\nambient = 1.0\ndiffuse = 0.0\nspecular = 0.0\n{effect}"));
            let gpu = gpu_render(ctx, sh, &s, &Prepared::new(&s).unwrap());
            let (w, h) = (s.width() as usize, s.height() as usize);
            let (mut hits, mut agree) = (0, 0);
            for py in 0..h {
                for px in 0..w {
                    let c = gpu.image.data[py * w + px];
                    if c[3] < 0.5 {
                        continue;
                    }
                    let (u, v) = ((px as f64 + 0.5) / w as f64, (py as f64 + 0.5) / h as f64);
                    // color_a where the checker is 0, color_b where it is 1.
                    let want = 1.0 - voltex::scene::effects::texture_2d::smooth_checker(u, v, 8.0);
                    hits += 1;
                    // The texel replaces the colour (strength 1), lit by the ambient term alone.
                    let got = c[0] as f64;
                    if (got - want).abs() >= 0.02 && hits - agree < 8 {
                        eprintln!("({px}, {py}) got {got} want {want}");
                    }
                    if (got - want).abs() < 0.02 {
                        agree += 1;
                    }
                }
            }
            eprintln!("{t}: {agree} of {hits} hit pixels show their own texel");
            assert!(hits > w * h / 5, "{t}: too few hits ({hits})");
            assert!(agree * 100 >= hits * 99, "{t}: only {agree} of {hits} hit pixels show their own texel");
        }
    });
}

#[test]
fn oop_and_iom_refuse_a_template_by_key() {
    for technique in ["oop", "iom"] {
        let text = format!("technique = \"{technique}\"\n[dataset]\nkind = \"bucky\"\nsize = 16\n[camera.template]\n");
        let e = parse(&text, "t", None, &[]).unwrap_err().to_string();
        assert!(e.contains("camera.template") && e.contains("technique = \"ios\""), "{e}");
    }
}
