use isph::case;
use isph::particles::Kind;
use isph::step::{self, Workspace};
fn main() {
    let c = case::load(std::path::Path::new("cases/dam_break.toml"), &std::env::args().skip(1).collect::<Vec<_>>()).unwrap();
    let (mut s, _) = case::build(&c).unwrap();
    let mut ws = Workspace::new(&s).unwrap();
    step::reorder(&mut s, &mut ws).unwrap();
    let t_end: f64 = std::env::var("END").unwrap().parse().unwrap();
    while s.time < t_end { step::step(&mut s, &mut ws, 1.0).unwrap(); }
    let p = &s.particles;
    let (i, _) = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).map(|i| (i, p.pressure[i])).fold((0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
    println!("worst {i} at {:?} p {:.0} u {:?} fs {} div {:.3}", p.position[i].0, p.pressure[i], p.velocity[i].0, p.free_surface[i], p.div_position[i]);
    // neighbours (current pairs are at the shifted-before positions)
    let pairs = &ws.neighbours.pairs;
    for k in pairs.range(i) {
        let j = pairs.neighbour[k] as usize;
        let r = pairs.rij[k];
        println!("  j {j:5} {:?} r/dx ({:6.2},{:6.2}) p {:9.0} u ({:6.3},{:6.3}) fs {}", p.kind[j], -r[0]/s.settings.dx, -r[1]/s.settings.dx, p.pressure[j], p.velocity[j][0], p.velocity[j][1], p.free_surface[j]);
    }
}
