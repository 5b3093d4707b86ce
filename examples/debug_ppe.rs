use isph::case;
use isph::step::{self, Workspace};
fn main() {
    let c = case::load(std::path::Path::new("cases/hydrostatic.toml"), &["shifting.enabled=false".into()]).unwrap();
    let (mut s, _) = case::build(&c).unwrap();
    let mut ws = Workspace::new(&s).unwrap();
    step::reorder(&mut s, &mut ws).unwrap();
    step::step(&mut s, &mut ws, 1.0).unwrap();
    let p = &s.particles;
    // column at x = 1.01
    let mut col: Vec<usize> = (0..p.len()).filter(|&i| (p.position[i][0] - 1.01).abs() < 1e-3 && p.position[i][1] > 0.85).collect();
    col.sort_by(|&a, &b| p.position[b][1].total_cmp(&p.position[a][1]));
    for &i in &col { println!("y {:.4} p {:.2} fs {} div {:.4} u {:?} exp {:.1}", p.position[i][1], p.pressure[i], p.free_surface[i], p.div_position[i], p.velocity[i].0, 9810.0*(0.99-p.position[i][1])); }
    let m = &ws.ppe.matrix;
    println!("rows {} nnz {}", m.rows(), m.nnz());
    let dry: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == isph::particles::Kind::Wall && p.free_surface[i]).collect();
    println!("dry walls {} of {}", dry.len(), p.count(isph::particles::Kind::Wall));
    for &i in dry.iter().take(5) { println!("  dry at {:?}", p.position[i].0); }
}
#[allow(dead_code)]
fn unused() {}
