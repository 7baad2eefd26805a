use pumaga_core::collision;
use pumaga_core::ik::PumaIk;
use pumaga_core::kinematics::{self, Data};
use pumaga_core::geometry::Scene;
use pumaga_core::robots::puma560;
use pumaga_ga::adjacency::{Adjacency, AdjacencyParams};
use pumaga_ga::workspace::Grid;
use pumaga_ga::{Limits, PlanningProblem};
use pumaga_core::nalgebra::Point3;
fn deg(v: [f64; 6]) -> Vec<f64> { v.iter().map(|x| x.to_radians()).collect() }
fn main() {
    let pb = PlanningProblem::new(puma560(), Scene::empty(), deg([59.09, -145.38, 13.03, 1.13, 31.68, 0.0]), deg([-34.65, -169.14, 58.56, 0.0, 15.78, 0.0]), Limits::default()).unwrap();
    let m = &pb.model;
    let mut d = Data::new(m);
    kinematics::forward(m, &mut d, &pb.start).unwrap();
    let ps = Point3::from(d.tool.translation.vector);
    kinematics::forward(m, &mut d, &pb.goal).unwrap();
    let pg = Point3::from(d.tool.translation.vector);
    println!("start {ps:?} goal {pg:?}");
    let grid = Grid::new(ps, pg, 0.09, 2, 1_000_000).unwrap();
    println!("pts {:?} dims {:?} delta {:?}", grid.prism_points(), grid.dims(), grid.delta());
    let mut p = AdjacencyParams::default();
    p.ga_fallback = false;
    let adj = Adjacency::new(&pb, grid.clone(), p).unwrap();
    let ik = PumaIk::new(m).unwrap();
    let mut ws = adj.workspace();
    let mut nb = Vec::new();
    grid.neighbours(grid.start_id(), &mut nb);
    let start = adj.start().clone();
    println!("self pairs {:?} self clearance start {:?}", m.self_collision_pairs, collision::self_clearance(m, &{let mut d=Data::new(m); kinematics::forward(m,&mut d,&pb.start).unwrap(); d}).distance);
    for (c, gw) in nb {
        let t = adj.target_pose(c);
        let sols = ik.solve(&t, &start.q);
        let r = adj.solve(&mut ws, grid.start_id(), &start, c);
        match sols {
            Ok(s) => {
                let q = s.iter().next().unwrap();
                let dq: Vec<f64> = q.iter().zip(&start.q).map(|(a,b)| a-b).collect();
                kinematics::forward(m, &mut d, q).unwrap();
                let cl = collision::clearance(m, &d, &pb.scene).distance;
                let sc = collision::self_clearance(m, &d).distance;
                println!("{:?} gw {gw} ok {} n {} dq {:.3?} clear {cl:.3} self {sc:.3}", grid.cell(c), r.is_some(), s.len(), dq);
            }
            Err(e) => println!("{:?} gw {gw} ik err {e}", grid.cell(c)),
        }
    }
}
