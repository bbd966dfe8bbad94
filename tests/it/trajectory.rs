//! Trajectory files read back bit for bit: a few frames of a running two-species fluid are
//! written as extended XYZ and as a LAMMPS dump, read back with the crate's readers and
//! compared with the simulation's state in id order (positions, velocities, species, box,
//! step, time) by exact equality, in 2D and 3D. Exactness is the claim (shortest round-trip
//! decimals), so there is no tolerance. Also: a truncated or corrupt file is an
//! `Error::FileFormat` naming the line, and a configuration read back starts a simulation.
//! A suspension's frames carry the molecule id of every particle (0 for the solvent, `k + 1`
//! for body `k`: XYZ `molecule:I:1`, LAMMPS `mol`) and read back bit for bit with it, in 2D
//! and 3D; a solvent-only run writes no such column.

use crate::common;

use dpd::Error;
use dpd::body::{BodyShape, Suspension};
use dpd::io::{Frame, LammpsDumpReader, LammpsDumpWriter, SpeciesNames, XyzReader, XyzWriter};
use dpd::prelude::*;
use dpd::simulation::every;
use std::path::PathBuf;

/// A fresh path in the temporary directory for this test process.
fn temp_path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("dpd-trajectory-{}-{name}", std::process::id()))
}

/// The shared two-species fluid (`common::two_species_fluid`), whose particles are cell-sorted
/// and so not in id order.
fn fluid<S: Space>(
    edge: f64,
) -> Simulation<S, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet> {
    common::two_species_fluid(edge, 11)
}

/// Runs `sim` for three times `interval` steps with both writers writing every `interval`-th
/// step to the temporary files `NAME.xyz` and `NAME.dump`, checks that the particles are then
/// not in id order, and returns the frames observed on the way and those the XYZ and LAMMPS
/// readers give back (the files removed).
fn write_and_read_back<S: Space>(
    sim: &mut Simulation<S, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>,
    name: &str,
    interval: u64,
) -> [Vec<Frame<S>>; 3] {
    let (xyz_path, dump_path) = (
        temp_path(&format!("{name}.xyz")),
        temp_path(&format!("{name}.dump")),
    );
    let mut expected = Vec::new();
    let mut writers = (
        every(interval, XyzWriter::create(&xyz_path).expect("xyz")).expect("every"),
        every(
            interval,
            LammpsDumpWriter::create(&dump_path).expect("dump"),
        )
        .expect("every"),
    );
    for _ in 0..3 {
        sim.run_observed(interval, &mut writers).expect("run");
        expected.push(Frame::of(sim));
    }
    drop(writers);
    assert!(
        sim.particles().ids().windows(2).any(|w| w[0] > w[1]),
        "cell order differs from id order"
    );
    let xyz: Vec<Frame<S>> = XyzReader::open(&xyz_path)
        .expect("open")
        .collect::<Result<_, _>>()
        .expect("xyz frames");
    let dump: Vec<Frame<S>> = LammpsDumpReader::open(&dump_path)
        .expect("open")
        .collect::<Result<_, _>>()
        .expect("dump frames");
    for path in [xyz_path, dump_path] {
        std::fs::remove_file(path).ok();
    }
    [expected, xyz, dump]
}

/// Writes frames every 7 steps over 21 steps with both writers, observing the expected frames
/// on the way, and checks that both readers give them back exactly.
fn round_trip<S: Space>(edge: f64) {
    let mut sim = fluid::<S>(edge);
    let [expected, xyz, dump] = write_and_read_back(&mut sim, &format!("{}d", S::DIM), 7);
    assert_eq!(xyz, expected, "XYZ round trip, {}D", S::DIM);
    assert_eq!(dump, expected, "LAMMPS dump round trip, {}D", S::DIM);
    assert_eq!(
        expected.iter().map(|f| f.step).collect::<Vec<_>>(),
        [7, 14, 21]
    );
    // The comparison is exact: the positions' bit patterns agree, negative zero included.
    let bits = |f: &Frame<S>| {
        f.particles
            .positions
            .iter()
            .map(|p| p[0].to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&xyz[2]), bits(&expected[2]));
}

#[test]
fn frames_read_back_bit_for_bit_in_2d() {
    round_trip::<D2>(6.0);
}

#[test]
fn frames_read_back_bit_for_bit_in_3d() {
    round_trip::<D3>(4.0);
}

#[test]
fn extended_xyz_header_is_what_ovito_and_ase_expect() {
    let sim = fluid::<D2>(6.0);
    let mut out = XyzWriter::new(Vec::new(), "memory");
    out.write_simulation(&sim).expect("write");
    let text = String::from_utf8(out.into_inner().expect("flush")).expect("utf-8");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "108");
    assert_eq!(
        lines[1],
        "Lattice=\"6.0 0.0 0.0 0.0 6.0 0.0 0.0 0.0 1.0\" \
         Properties=species:S:1:pos:R:3:velo:R:3:id:I:1:Z:I:1 Time=0.0 Step=0 pbc=\"T T F\""
    );
    // Particle 0 is species 1 ("B", Z = 2), in id order, with a zero z.
    let first: Vec<&str> = lines[2].split(' ').collect();
    assert_eq!(
        (first[0], first[3], first[6], first[7], first[8]),
        ("B", "0.0", "0.0", "0", "2")
    );
    assert!(lines[3].starts_with("A ") && lines[3].ends_with(" 1 1"));
}

#[test]
fn lammps_dump_counts_from_one() {
    let sim = fluid::<D3>(4.0);
    let mut out = LammpsDumpWriter::new(Vec::new(), "memory");
    out.write_simulation(&sim).expect("write");
    let text = String::from_utf8(out.into_inner().expect("flush")).expect("utf-8");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[..13],
        [
            "ITEM: TIME",
            "0.0",
            "ITEM: TIMESTEP",
            "0",
            "ITEM: NUMBER OF ATOMS",
            "192",
            "ITEM: BOX BOUNDS pp pp pp",
            "0.0 4.0",
            "0.0 4.0",
            "0.0 4.0",
            "ITEM: ATOMS id type x y z vx vy vz",
            lines[11],
            lines[12],
        ]
    );
    assert!(lines[11].starts_with("1 2 ") && lines[12].starts_with("2 1 "));
}

#[test]
fn custom_species_names_round_trip() {
    let names = SpeciesNames::new(["W", "C"]).expect("names");
    let sim = fluid::<D3>(4.0);
    let mut out = XyzWriter::new(Vec::new(), "memory").with_species_names(names.clone());
    out.write_simulation(&sim).expect("write");
    let bytes = out.into_inner().expect("flush");
    let text = std::str::from_utf8(&bytes).expect("utf-8");
    assert!(
        text.lines()
            .nth(1)
            .expect("comment")
            .contains("Properties=species:S:1:pos:R:3:velo:R:3:id:I:1 ")
    );
    assert!(text.lines().nth(2).expect("row").starts_with("C "));
    let frame = XyzReader::<D3, _>::new(bytes.as_slice(), "memory")
        .with_species_names(names)
        .read_frame()
        .expect("read")
        .expect("a frame");
    assert_eq!(frame, Frame::of(&sim));
    let mut too_few = XyzWriter::new(Vec::new(), "memory")
        .with_species_names(SpeciesNames::new(["W"]).expect("names"));
    assert!(matches!(
        too_few.write_simulation(&sim),
        Err(Error::SpeciesNames(_))
    ));
    assert!(matches!(
        SpeciesNames::new(["A", "A"]),
        Err(Error::SpeciesNames(_))
    ));
    assert!(matches!(
        SpeciesNames::new(["two words"]),
        Err(Error::SpeciesNames(_))
    ));
}

#[test]
fn a_frame_read_back_starts_a_simulation_that_continues_the_run() {
    let mut sim = fluid::<D2>(6.0);
    sim.run(10).expect("run");
    let mut out = XyzWriter::new(Vec::new(), "memory");
    out.write_simulation(&sim).expect("write");
    let bytes = out.into_inner().expect("flush");
    let frame = XyzReader::<D2, _>::new(bytes.as_slice(), "memory")
        .next()
        .expect("a frame")
        .expect("read");
    let restarted = Simulation::builder(frame.periodic_box)
        .particles(frame.particles)
        .pair_force(sim.pair_force().clone())
        .time_step(0.03)
        .build()
        .expect("simulation from the frame");
    assert_eq!(restarted.state_hash(), sim.state_hash());
}

/// The error of reading `text` as a 3D extended XYZ file.
fn xyz_error(text: &str) -> String {
    let mut reader = XyzReader::<D3, _>::new(text.as_bytes(), "bad.xyz");
    loop {
        match reader.read_frame() {
            Ok(Some(_)) => continue,
            Ok(None) => panic!("no error in {text:?}"),
            Err(Error::FileFormat { path, reason }) => {
                assert_eq!(path, PathBuf::from("bad.xyz"));
                return reason;
            }
            Err(other) => panic!("not a file-format error: {other}"),
        }
    }
}

const HEADER_3D: &str =
    "Lattice=\"4.0 0.0 0.0 0.0 4.0 0.0 0.0 0.0 4.0\" Properties=species:S:1:pos:R:3:id:I:1 Step=3";

#[test]
fn a_truncated_or_corrupt_xyz_file_is_a_file_format_error_naming_the_line() {
    let good = format!("2\n{HEADER_3D}\nA 1.0 1.0 1.0 0\nB 2.0 2.0 2.0 1\n");
    assert_eq!(
        XyzReader::<D3, _>::new(good.as_bytes(), "good.xyz").count(),
        1
    );
    // The second frame ends after its first particle: the missing line is line 8.
    let truncated = format!("{good}2\n{HEADER_3D}\nA 1.0 1.0 1.0 0\n");
    let reason = xyz_error(&truncated);
    assert!(
        reason.starts_with("line 8: the file ends inside a frame"),
        "{reason}"
    );
    assert!(
        xyz_error(&format!("2\n{HEADER_3D}\nA 1.0 x 1.0 0\n"))
            .starts_with("line 3: cannot read a position from 'x'")
    );
    assert!(
        xyz_error(&format!(
            "2\n{HEADER_3D}\nA 1.0 1.0 1.0 0\nA 2.0 2.0 2.0 0\n"
        ))
        .starts_with("line 4: particle id 0 appears twice")
    );
    assert!(
        xyz_error(&format!("1\n{HEADER_3D}\nW7 1.0 1.0 1.0 0\n"))
            .starts_with("line 3: unknown species name 'W7'")
    );
    assert!(xyz_error("1\nProperties=pos:R:3\n1.0 1.0 1.0\n").starts_with("line 2: no Lattice"));
    assert!(xyz_error("1\nLattice=\"4 1 0 0 4 0 0 0 4\"\n1.0 1.0 1.0\n").contains("tilted"));
    assert!(xyz_error("many\n").starts_with("line 1: cannot read the particle count"));
}

#[test]
fn a_2d_reader_refuses_a_3d_configuration() {
    let text =
        "1\nLattice=\"4.0 0.0 0.0 0.0 4.0 0.0 0.0 0.0 4.0\" Properties=pos:R:3\n1.0 1.0 0.5\n";
    let error = XyzReader::<D2, _>::new(text.as_bytes(), "3d.xyz")
        .read_frame()
        .unwrap_err();
    assert!(
        error
            .to_string()
            .contains("line 3: the position has a z component 0.5 in a 2D frame"),
        "{error}"
    );
}

#[test]
fn a_truncated_or_foreign_lammps_dump_is_a_file_format_error_naming_the_line() {
    let sim = fluid::<D2>(6.0);
    let mut out = LammpsDumpWriter::new(Vec::new(), "memory");
    out.write_simulation(&sim).expect("write");
    let text = String::from_utf8(out.into_inner().expect("flush")).expect("utf-8");
    // Cut after the 50th atom line: 11 header lines, so line 62 is missing.
    let cut: String = text.lines().take(61).map(|l| format!("{l}\n")).collect();
    let error = LammpsDumpReader::<D2, _>::new(cut.as_bytes(), "cut.dump")
        .read_frame()
        .unwrap_err();
    let Error::FileFormat { reason, .. } = error else {
        panic!("{error}")
    };
    assert!(
        reason.starts_with("line 62: the file ends inside a frame"),
        "{reason}"
    );
    let open_box = text.replace("pp pp pp", "pp ff pp");
    let error = LammpsDumpReader::<D2, _>::new(open_box.as_bytes(), "f.dump")
        .read_frame()
        .unwrap_err();
    assert!(
        error
            .to_string()
            .contains("line 7: the box must be periodic"),
        "{error}"
    );
    let zero_id = text.replacen("\n1 2 ", "\n0 2 ", 1);
    let error = LammpsDumpReader::<D2, _>::new(zero_id.as_bytes(), "z.dump")
        .read_frame()
        .unwrap_err();
    assert!(
        error
            .to_string()
            .contains("line 12: atom ids and types start at 1"),
        "{error}"
    );
    let missing = std::env::temp_dir().join("dpd-no-such-dir/none.dump");
    assert!(matches!(
        LammpsDumpReader::<D2>::open(&missing),
        Err(Error::Io {
            kind: std::io::ErrorKind::NotFound,
            ..
        })
    ));
    assert!(matches!(XyzWriter::create(&missing), Err(Error::Io { .. })));
}

// colloids
// ---------------------------------------------------------------------------------------------

/// A small suspension at density 3: three 4-site discs in a 6 x 6 box (108 particles) in 2D,
/// two 7-site octahedra in a 4 x 4 x 4 box (192 particles) in 3D.
fn suspension<S: Space>(shape: BodyShape<S>, edge: f64, colloids: usize) -> DpdSimulation<S> {
    let b = PeriodicBox::<S>::cubic(edge).expect("box");
    let s = Suspension::builder(b, shape, 3.0)
        .colloids(colloids)
        .cutoff(1.0)
        .seed(4)
        .build()
        .expect("suspension");
    Simulation::builder(b)
        .particles(s.particles)
        .bodies(s.bodies)
        .pair_force(SoftRepulsion::new(25.0, 1.0).expect("force"))
        .thermostat(common::groot_warren_thermostat(0.5))
        .time_step(0.01)
        .seed(9)
        .build()
        .expect("simulation")
}

fn discs() -> DpdSimulation<D2> {
    suspension(BodyShape::paper_disc(4, 3.0).expect("disc"), 6.0, 3)
}

fn octahedra() -> DpdSimulation<D3> {
    suspension(
        BodyShape::octahedron(0.3, true).expect("octahedron"),
        4.0,
        2,
    )
}

/// Frames every 5 steps over 15 steps with both writers read back exactly, molecule ids
/// included, and the molecule ids say what `Bodies::body_of` says.
fn colloid_round_trip<S: Space>(mut sim: DpdSimulation<S>) {
    let [expected, xyz, dump] = write_and_read_back(&mut sim, &format!("colloids-{}d", S::DIM), 5);
    assert_eq!(xyz, expected, "XYZ round trip with bodies, {}D", S::DIM);
    assert_eq!(
        dump,
        expected,
        "LAMMPS dump round trip with bodies, {}D",
        S::DIM
    );
    let bodies = sim.bodies();
    let n = sim.particles().len();
    let molecules = xyz[2].molecules.as_deref().expect("molecule ids");
    assert_eq!(molecules.len(), n);
    for id in 0..n as u32 {
        assert_eq!(xyz[2].body_of(id), bodies.body_of(id), "particle {id}");
        let molecule = bodies.body_of(id).map_or(0, |k| k as u32 + 1);
        assert_eq!(molecules[id as usize], molecule, "particle {id}");
    }
    for k in 0..bodies.len() {
        for &id in bodies.constituents(k) {
            assert_eq!(molecules[id as usize], k as u32 + 1);
        }
    }
    let constituents: usize = (0..bodies.len())
        .map(|k| bodies.constituents(k).len())
        .sum();
    assert_eq!(
        molecules.iter().filter(|&&m| m == 0).count(),
        n - constituents
    );
    // Exact: every position and velocity bit pattern agrees.
    let bits = |f: &Frame<S>| {
        let p = &f.particles;
        p.positions
            .iter()
            .chain(&p.velocities)
            .flat_map(|v| (0..S::DIM).map(move |axis| v[axis].to_bits()))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&xyz[2]), bits(&expected[2]));
    assert_eq!(bits(&dump[2]), bits(&expected[2]));
}

#[test]
fn colloid_frames_read_back_bit_for_bit_with_molecule_ids_in_2d() {
    colloid_round_trip(discs());
}

#[test]
fn colloid_frames_read_back_bit_for_bit_with_molecule_ids_in_3d() {
    colloid_round_trip(octahedra());
}

#[test]
fn molecule_columns_are_what_ovito_expects_and_only_with_bodies() {
    let sim = discs();
    let mut out = XyzWriter::new(Vec::new(), "memory");
    out.write_simulation(&sim).expect("write");
    let text = String::from_utf8(out.into_inner().expect("flush")).expect("utf-8");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[1],
        "Lattice=\"6.0 0.0 0.0 0.0 6.0 0.0 0.0 0.0 1.0\" \
         Properties=species:S:1:pos:R:3:velo:R:3:id:I:1:Z:I:1:molecule:I:1 \
         Time=0.0 Step=0 pbc=\"T T F\""
    );
    // Particle 0 is body 0's centre (molecule 1); particle 107 is solvent (molecule 0).
    assert!(
        lines[2].starts_with("A ") && lines[2].ends_with(" 0 1 1"),
        "{}",
        lines[2]
    );
    assert!(lines[109].ends_with(" 107 1 0"), "{}", lines[109]);
    // Custom names: no Z column, the molecule column still last.
    let mut named = XyzWriter::new(Vec::new(), "memory")
        .with_species_names(SpeciesNames::new(["W"]).expect("names"));
    named.write_simulation(&sim).expect("write");
    let named = String::from_utf8(named.into_inner().expect("flush")).expect("utf-8");
    assert!(named.contains("Properties=species:S:1:pos:R:3:velo:R:3:id:I:1:molecule:I:1 "));
    assert!(named.lines().nth(6).expect("row").ends_with(" 4 2"));

    let mut out = LammpsDumpWriter::new(Vec::new(), "memory");
    out.write_simulation(&sim).expect("write");
    let text = String::from_utf8(out.into_inner().expect("flush")).expect("utf-8");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[10], "ITEM: ATOMS id mol type x y z vx vy vz");
    assert!(lines[11].starts_with("1 1 1 "), "{}", lines[11]);
    assert!(lines[15].starts_with("5 2 1 "), "{}", lines[15]);
    assert!(lines[118].starts_with("108 0 1 "), "{}", lines[118]);

    // Without bodies: no column, and the frame has no molecule ids.
    let fluid = fluid::<D2>(6.0);
    let frame = Frame::of(&fluid);
    assert_eq!(frame.molecules, None);
    assert_eq!(frame.body_of(0), None);
    let mut out = LammpsDumpWriter::new(Vec::new(), "memory");
    out.write(&frame).expect("write");
    let text = String::from_utf8(out.into_inner().expect("flush")).expect("utf-8");
    assert!(text.contains("ITEM: ATOMS id type x y z vx vy vz\n"));
    let back = LammpsDumpReader::<D2, _>::new(text.as_bytes(), "memory")
        .read_frame()
        .expect("read")
        .expect("a frame");
    assert_eq!(back, frame);
}

#[test]
fn a_frame_with_molecule_ids_writes_them_and_must_have_one_per_particle() {
    let mut frame = Frame::of(&fluid::<D3>(4.0));
    let n = frame.particles.len();
    frame.molecules = Some((0..n as u32).map(|id| id % 3).collect());
    let mut out = XyzWriter::new(Vec::new(), "memory");
    out.write(&frame).expect("write");
    let bytes = out.into_inner().expect("flush");
    let back = XyzReader::<D3, _>::new(bytes.as_slice(), "memory")
        .read_frame()
        .expect("read")
        .expect("a frame");
    assert_eq!(back, frame);
    assert_eq!(
        (back.body_of(0), back.body_of(1), back.body_of(5)),
        (None, Some(0), Some(1))
    );
    assert_eq!(back.body_of(n as u32), None);
    frame.molecules = Some(vec![0; n - 1]);
    for result in [
        XyzWriter::new(Vec::new(), "memory").write(&frame),
        LammpsDumpWriter::new(Vec::new(), "memory").write(&frame),
    ] {
        assert!(
            matches!(
                result,
                Err(Error::LengthMismatch { got, expected, .. }) if got == n - 1 && expected == n
            ),
            "{result:?}"
        );
    }
}

#[test]
fn foreign_molecule_columns_are_read_in_id_order_and_bad_ones_refused() {
    // Another program's XYZ: a molecule column before pos, rows out of id order.
    let text = "2\nLattice=\"4.0 0.0 0.0 0.0 4.0 0.0 0.0 0.0 4.0\" \
                Properties=id:I:1:molecule:I:1:species:S:1:pos:R:3\n\
                1 7 A 1.0 1.0 1.0\n0 0 A 2.0 2.0 2.0\n";
    let frame = XyzReader::<D3, _>::new(text.as_bytes(), "other.xyz")
        .read_frame()
        .expect("read")
        .expect("a frame");
    assert_eq!(frame.molecules, Some(vec![0, 7]));
    assert_eq!(frame.body_of(1), Some(6));
    assert!(
        xyz_error(&text.replace(" 7 A", " -1 A"))
            .starts_with("line 3: cannot read a molecule id from '-1'")
    );
    assert!(xyz_error(&text.replace("molecule:I:1", "molecule:R:1")).contains("molecule:R:1"));
    // A LAMMPS dump with mol last, rows out of order.
    let dump = "ITEM: TIMESTEP\n3\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n\
                0 4\n0 4\n0 4\nITEM: ATOMS id type x y z mol\n2 1 1 1 1 0\n1 1 2 2 2 5\n";
    let frame = LammpsDumpReader::<D3, _>::new(dump.as_bytes(), "other.dump")
        .read_frame()
        .expect("read")
        .expect("a frame");
    assert_eq!(frame.molecules, Some(vec![5, 0]));
    let error = LammpsDumpReader::<D3, _>::new(dump.replace(" 5\n", " x\n").as_bytes(), "m.dump")
        .read_frame()
        .unwrap_err();
    assert!(
        error
            .to_string()
            .contains("line 11: cannot read a molecule id from 'x'"),
        "{error}"
    );
}
