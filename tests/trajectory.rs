//! Trajectory files read back bit for bit: a few frames of a running two-species fluid are
//! written as extended XYZ and as a LAMMPS dump, read back with the crate's readers and
//! compared with the simulation's state in id order (positions, velocities, species, box,
//! step, time) by exact equality, in 2D and 3D. Exactness is the claim (shortest round-trip
//! decimals), so there is no tolerance. Also: a truncated or corrupt file is an
//! `Error::FileFormat` naming the line, and a configuration read back starts a simulation.

mod common;

use dpd::Error;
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

/// Writes frames every 7 steps over 21 steps with both writers, observing the expected frames
/// on the way, and checks that both readers give them back exactly.
fn round_trip<S: Space>(edge: f64) {
    let mut sim = fluid::<S>(edge);
    let (xyz_path, dump_path) = (
        temp_path(&format!("{}d.xyz", S::DIM)),
        temp_path(&format!("{}d.dump", S::DIM)),
    );
    let mut expected = Vec::new();
    let mut writers = (
        every(7, XyzWriter::create(&xyz_path).expect("xyz")).expect("every"),
        every(7, LammpsDumpWriter::create(&dump_path).expect("dump")).expect("every"),
    );
    for _ in 0..3 {
        sim.run_observed(7, &mut writers).expect("run");
        expected.push(Frame::of(&sim));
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
    for path in [xyz_path, dump_path] {
        std::fs::remove_file(path).ok();
    }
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
