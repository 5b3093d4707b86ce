use isph::case;
use isph::particles::Kind;
use isph::step::{self, Workspace};
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let c = case::load(std::path::Path::new(&std::env::var("CASE").unwrap_or("cases/dam_break.toml".into())), &args).unwrap();
    let (mut s, _) = case::build(&c).unwrap();
    let mut ws = Workspace::new(&s).unwrap();
    step::reorder(&mut s, &mut ws).unwrap();
    let end: f64 = std::env::var("END").ok().and_then(|v| v.parse().ok()).unwrap_or(0.2);
    while s.time < end {
        let st = match step::step(&mut s, &mut ws, 1.0) { Ok(st) => st, Err(e) => { println!("{e}"); break } };
        let p = &s.particles;
        let (i, u) = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).map(|i| (i, p.velocity[i].norm())).fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        let (ip, pmax) = (0..p.len()).map(|i| (i, p.pressure[i].abs())).fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        if s.time > std::env::var("FROM").ok().and_then(|v| v.parse().ok()).unwrap_or(0.12) { println!("t {:.5} dt {:.2e} umax {:.3} at {:?} fs {} div {:.3} pmax {:.0} ({:?} at {:?} fs {} div {:.3} nb {}) it {} shift {:.3}", s.time, st.dt, u, p.position[i].0, p.free_surface[i], p.div_position[i], pmax, p.kind[ip], p.position[ip].0, p.free_surface[ip], p.div_position[ip], ws.neighbours.pairs.range(ip).len(), st.ppe.iterations, st.max_shift_dx); }
    }
}
