//! AT and navdata codecs against the protocol's facts.

use proptest::prelude::*;
use pvtol_station::link::at::{self, AtCommand, AtEncoder, AtError, Pcmd, RefRequest};
use pvtol_station::link::navdata::{
    self, DroneState, Navdata, NavdataDemo, NavdataError, NavdataTime, RawOption, StateBit,
};

#[test]
fn float_arguments_match_the_protocol_vectors() {
    for (v, i) in [
        (-0.8f32, -1085485875),
        (0.8, 1061997773),
        (0.75, 1061158912),
        (0.5, 1056964608),
        (1.0, 1065353216),
        (-1.0, -1082130432),
        (0.0, 0),
    ] {
        assert_eq!(at::float_arg(v), i, "{v}");
        assert_eq!(at::float_from_arg(i), v);
    }
}

#[test]
fn ref_values_are_the_guides() {
    let mut e = AtEncoder::default();
    let d = e.encode(&[
        AtCommand::land(),
        AtCommand::takeoff(),
        AtCommand::emergency(),
    ]);
    assert_eq!(d.len(), 1);
    assert_eq!(
        String::from_utf8(d[0].clone()).unwrap(),
        "AT*REF=1,290717696\rAT*REF=2,290718208\rAT*REF=3,290717952\r"
    );
    assert_eq!(at::ref_request(290718208), RefRequest::TakeOff);
    assert_eq!(at::ref_request(290717696), RefRequest::Land);
    assert_eq!(at::ref_request(290717952), RefRequest::Emergency);
    // Bare styles some clients send.
    assert_eq!(at::ref_request(512), RefRequest::TakeOff);
    assert_eq!(at::ref_request(0), RefRequest::Land);
    assert_eq!(at::ref_request(256), RefRequest::Emergency);
}

#[test]
fn pcmd_is_encoded_with_float_bits_and_sanitized() {
    let mut e = AtEncoder::default();
    let d = e.encode(&[AtCommand::Pcmd(Pcmd::progressive(0.0, -0.8, 0.5, 0.0))]);
    assert_eq!(
        String::from_utf8(d[0].clone()).unwrap(),
        "AT*PCMD=1,1,0,-1085485875,1056964608,0\r"
    );
    // Out of range is clamped; non-finite becomes the hover command.
    assert_eq!(Pcmd::progressive(3.0, -7.0, 0.2, 0.0).pitch, -1.0);
    assert_eq!(Pcmd::progressive(f64::NAN, 0.1, 0.0, 0.0), Pcmd::HOVER);
    let raw = Pcmd {
        flag: 1,
        roll: f32::INFINITY,
        pitch: 2.0,
        gaz: 0.0,
        yaw: 0.0,
    };
    let text = AtCommand::Pcmd(raw).encode(9);
    assert_eq!(
        text, "AT*PCMD=9,0,0,0,0,0\r",
        "nothing non-finite is ever written"
    );
}

#[test]
fn packing_never_exceeds_1024_bytes_and_sequence_increases() {
    let mut e = AtEncoder::default();
    let cmds: Vec<AtCommand> = (0..200)
        .map(|i| AtCommand::Pcmd(Pcmd::progressive(0.001 * i as f64, -0.2, 0.1, 0.0)))
        .collect();
    let datagrams = e.encode(&cmds);
    assert!(datagrams.len() > 1);
    assert!(
        datagrams
            .iter()
            .all(|d| d.len() <= at::MAX_DATAGRAM && d.ends_with(b"\r"))
    );
    let seqs: Vec<u32> = datagrams
        .iter()
        .flat_map(|d| at::decode_datagram(d))
        .map(|r| r.unwrap().0)
        .collect();
    assert_eq!(seqs, (1..=200).collect::<Vec<_>>());
    assert_eq!(e.next_seq(), 201);
}

#[test]
fn every_command_kind_round_trips() {
    let cmds = vec![
        AtCommand::takeoff(),
        AtCommand::Pcmd(Pcmd::progressive(0.25, -0.5, 0.75, -1.0)),
        AtCommand::PcmdMag {
            pcmd: Pcmd::progressive(0.1, 0.2, 0.3, 0.4),
            psi: -0.5,
            psi_accuracy: 0.25,
        },
        AtCommand::Ftrim,
        AtCommand::Calib { device: 0 },
        AtCommand::Config {
            key: "general:navdata_demo".into(),
            value: "TRUE".into(),
        },
        AtCommand::ConfigIds {
            session: "d2e081a3".into(),
            profile: "be27e2e4".into(),
            application: "d87f7e0c".into(),
        },
        AtCommand::Ctrl { mode: 5, arg: 0 },
        AtCommand::Comwdg,
    ];
    let mut e = AtEncoder::default();
    let d = e.encode(&cmds);
    let decoded: Vec<AtCommand> = d
        .iter()
        .flat_map(|d| at::decode_datagram(d))
        .map(|r| r.unwrap().1)
        .collect();
    assert_eq!(decoded, cmds);
}

#[test]
fn decoder_accepts_lf_and_rejects_malformed_commands_with_a_reason() {
    let ok = at::decode_datagram(b"AT*REF=7,512\nAT*COMWDG=8\n");
    assert_eq!(
        ok,
        vec![
            Ok((7, AtCommand::Ref { input: 512 })),
            Ok((8, AtCommand::Comwdg))
        ]
    );
    let cases: Vec<(&[u8], AtError)> = vec![
        (b"REF=1,0\r", AtError::NoPrefix("REF=1,0".into())),
        (b"AT*REF\r", AtError::NoEquals("REF".into())),
        (b"AT*FLY=1\r", AtError::Unknown("FLY".into())),
        (
            b"AT*REF=x,0\r",
            AtError::BadSeq {
                name: "REF".into(),
                got: "x".into(),
            },
        ),
        (
            b"AT*PCMD=1,1,0,0\r",
            AtError::ArgCount {
                name: "PCMD".into(),
                expected: 5,
                got: 3,
            },
        ),
        (
            b"AT*PCMD=1,1,0,abc,0,0\r",
            AtError::BadArg {
                name: "PCMD".into(),
                index: 3,
                got: "abc".into(),
                expected: "a float as its signed 32-bit integer bits",
            },
        ),
        (
            b"AT*PCMD=1,1,2143289344,0,0,0\r",
            AtError::BadArg {
                name: "PCMD".into(),
                index: 2,
                got: "2143289344".into(),
                expected: "a finite float",
            },
        ),
        (
            b"AT*CONFIG=1,\"general:navdata_demo,TRUE\r",
            AtError::Unterminated("CONFIG".into()),
        ),
    ];
    for (bytes, expected) in cases {
        assert_eq!(
            at::decode_datagram(bytes),
            vec![Err(expected.clone())],
            "{}",
            String::from_utf8_lossy(bytes)
        );
        assert!(!expected.to_string().is_empty());
    }
    assert_eq!(
        at::decode_datagram(&[b'A'; 1025]),
        vec![Err(AtError::TooLong(1025))]
    );
    assert!(matches!(
        at::decode_datagram(&[0xff, 0xfe]).as_slice(),
        [Err(AtError::NotText(_))]
    ));
}

fn sample_navdata() -> Navdata {
    let mut state = DroneState::default();
    state.set(StateBit::Flying, true);
    state.set(StateBit::NavdataDemo, true);
    state.set(StateBit::ComWatchdog, true);
    let mut detection = [0u8; 104];
    detection
        .iter_mut()
        .enumerate()
        .for_each(|(i, b)| *b = i as u8);
    Navdata {
        header: navdata::HEADER,
        state,
        sequence: 4242,
        vision_defined: 1,
        demo: Some(NavdataDemo {
            ctrl_state: navdata::ControlState::Hovering.ctrl_state() | 3,
            battery_percent: 87,
            theta_mdeg: -1234.5,
            phi_mdeg: 250.25,
            psi_mdeg: 90000.0,
            altitude_mm: 1500,
            vx_mmps: 123.0,
            vy_mmps: -4.5,
            vz_mmps: 7.0,
            num_frames: 99,
            detection,
        }),
        time: Some(NavdataTime::from_secs(12.345678)),
        unknown: vec![
            RawOption {
                tag: 16,
                payload: vec![1, 2, 3, 4, 5, 6],
            },
            RawOption {
                tag: 27,
                payload: vec![],
            },
        ],
    }
}

#[test]
fn navdata_round_trips_every_field() {
    let nd = sample_navdata();
    let bytes = navdata::encode(&nd);
    let back = navdata::parse(&bytes).unwrap();
    assert_eq!(back, nd);
    let demo = back.demo.unwrap();
    assert_eq!(demo.control_state(), Some(navdata::ControlState::Hovering));
    assert_eq!(demo.altitude_mm, 1500);
    assert_eq!(
        back.state.names(),
        vec!["flying", "navdata_demo", "com_watchdog"]
    );
    assert!((back.time.unwrap().secs() - 12.345678).abs() < 1e-6);
    let boot = navdata::encode_bootstrap(DroneState(1 << 11), 1);
    assert_eq!(boot.len(), 24);
    assert!(
        navdata::parse(&boot)
            .unwrap()
            .state
            .get(StateBit::NavdataBootstrap)
    );
}

#[test]
fn malformed_navdata_gives_each_error() {
    let good = navdata::encode(&sample_navdata());
    let with = |f: &dyn Fn(&mut Vec<u8>)| {
        let mut b = good.clone();
        f(&mut b);
        navdata::parse(&b)
    };
    assert_eq!(
        with(&|b| b[0] = 0),
        Err(NavdataError::BadHeader(0x55667700))
    );
    assert_eq!(navdata::parse(&good[..20]), Err(NavdataError::TooShort(20)));
    assert_eq!(
        navdata::parse(&vec![0u8; 5000]),
        Err(NavdataError::TooLong(5000))
    );
    // First option (demo at byte 16): size 2, and size past the end.
    assert_eq!(
        with(&|b| b[18..20].copy_from_slice(&2u16.to_le_bytes())),
        Err(NavdataError::OptionTooSmall {
            offset: 16,
            tag: 0,
            size: 2
        })
    );
    let len = good.len();
    assert_eq!(
        with(&|b| b[18..20].copy_from_slice(&4000u16.to_le_bytes())),
        Err(NavdataError::OptionPastEnd {
            offset: 16,
            tag: 0,
            size: 4000,
            len
        })
    );
    // Checksum: wrong, and missing.
    let flipped = with(&|b| b[30] ^= 0x01);
    assert!(
        matches!(flipped, Err(NavdataError::Checksum { .. })),
        "{flipped:?}"
    );
    assert_eq!(
        navdata::parse(&good[..len - 8]),
        Err(NavdataError::MissingChecksum)
    );
    assert_eq!(
        with(&|b| b[18..20].copy_from_slice(&100u16.to_le_bytes())),
        Err(NavdataError::BadDemoSize(100))
    );
}

proptest! {
    #[test]
    fn arbitrary_bytes_never_panic_the_parsers(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = navdata::parse(&bytes);
        let _ = at::decode_datagram(&bytes);
    }

    #[test]
    fn mutated_valid_packets_never_panic(idx in 0usize..200, val in any::<u8>(), cut in 0usize..220) {
        let mut b = navdata::encode(&sample_navdata());
        let i = idx % b.len();
        b[i] = val;
        b.truncate(cut.max(1).min(b.len()));
        let _ = navdata::parse(&b);
    }
}

#[test]
fn state_bits_sit_at_the_protocol_s_bit_numbers_with_their_names() {
    for (i, b) in StateBit::ALL.iter().enumerate() {
        assert_eq!(*b as usize, i, "{b:?}");
        assert_eq!(b.name(), navdata::STATE_BIT_NAMES[i]);
    }
    // ARDRONE_FLY_MASK, ARDRONE_COMMAND_MASK, ARDRONE_NAVDATA_DEMO_MASK, ARDRONE_NAVDATA_BOOTSTRAP,
    // ARDRONE_COM_WATCHDOG_MASK, ARDRONE_EMERGENCY_MASK.
    for (b, bit, name) in [
        (StateBit::Flying, 0, "flying"),
        (StateBit::CommandAck, 6, "command_ack"),
        (StateBit::NavdataDemo, 10, "navdata_demo"),
        (StateBit::NavdataBootstrap, 11, "navdata_bootstrap"),
        (StateBit::ComWatchdog, 30, "com_watchdog"),
        (StateBit::Emergency, 31, "emergency"),
    ] {
        assert_eq!((b as u8, b.name()), (bit, name));
    }
    assert_eq!(
        DroneState(1 | 1 << 6 | 1 << 31).names(),
        ["flying", "command_ack", "emergency"]
    );
}

/// One AT command line in the protocol's shape: a known (or unknown) name, a sequence number, and mostly
/// arguments of the right kinds and number (integers, PCMD floats as their int32 bits, quoted strings),
/// sometimes arguments of any kind and number.
fn at_line() -> impl Strategy<Value = String> {
    let int = || any::<i32>().prop_map(|i| i.to_string()).boxed();
    let float = || {
        prop_oneof![
            (-1.5f32..1.5).prop_map(|f| (f.to_bits() as i32).to_string()),
            any::<u32>().prop_map(|b| (b as i32).to_string()),
        ]
        .boxed()
    };
    let string = || "[ -!#-~]{0,12}".prop_map(|s| format!("\"{s}\"")).boxed();
    let any_arg = prop_oneof![int(), float(), string(), "[ -~]{0,6}".boxed()];
    // (name, the kinds of its arguments): 0 int, 1 float, 2 string.
    let commands: [(&str, &[u8]); 10] = [
        ("REF", &[0]),
        ("PCMD", &[0, 1, 1, 1, 1]),
        ("PCMD_MAG", &[0, 1, 1, 1, 1, 1, 1]),
        ("FTRIM", &[]),
        ("CALIB", &[0]),
        ("CONFIG", &[2, 2]),
        ("CONFIG_IDS", &[2, 2, 2]),
        ("CTRL", &[0, 0]),
        ("COMWDG", &[]),
        ("LED", &[0, 1, 0, 0]),
    ];
    let typed = proptest::sample::select(commands.to_vec()).prop_flat_map(move |(name, kinds)| {
        let args: Vec<BoxedStrategy<String>> = kinds
            .iter()
            .map(|k| match k {
                0 => int(),
                1 => float(),
                _ => string(),
            })
            .collect();
        (Just(name), args)
    });
    let untyped = (
        proptest::sample::select(commands.map(|(n, _)| n).to_vec()),
        proptest::collection::vec(any_arg, 0..9),
    );
    (prop_oneof![3 => typed, 1 => untyped], any::<u32>()).prop_map(|((n, args), seq)| {
        let mut s = format!("AT*{n}={seq}");
        for a in args {
            s.push(',');
            s.push_str(&a);
        }
        s.push('\r');
        s
    })
}

proptest! {
    #[test]
    fn what_the_at_decoder_accepts_re_encodes_to_text_it_reads_back_the_same(lines in proptest::collection::vec(at_line(), 1..6)) {
        let datagram = lines.concat();
        for (seq, cmd) in at::decode_datagram(datagram.as_bytes()).into_iter().flatten() {
            let text = cmd.encode(seq);
            let again = at::decode_datagram(text.as_bytes());
            prop_assert_eq!(again.len(), 1, "{}", text);
            let (seq2, cmd2) = again[0].clone().map_err(|e| TestCaseError::fail(format!("{text}: {e}")))?;
            prop_assert_eq!(seq2, seq);
            // The encoder sanitizes PCMD values (non-finite to 0, clamped to [-1, 1]), so compare texts.
            prop_assert_eq!(cmd2.encode(seq), text);
        }
    }
}
