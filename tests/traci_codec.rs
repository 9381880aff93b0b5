//! Codec tests without SUMO: golden bytes per command, property-based round trips over random
//! values and split points, and robustness against arbitrary bytes.

use proptest::prelude::*;
use traco_sumo::traci::codec::*;
use traco_sumo::traci::constants::vehicle_var as vv;
use traco_sumo::traci::*;

/// The encoded commands of a batch (without the 4-byte message length).
fn commands(batch: &Batch) -> &[u8] {
    &batch.message()[4..]
}

fn hex(s: &str) -> Vec<u8> {
    let s: String = s.split_whitespace().collect();
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

// ---- golden bytes: requests ------------------------------------------------------------------

#[test]
fn golden_set_speed_then_step() {
    // The TRACI.md §2 example, verified against SUMO 1.15.
    let mut b = Batch::new();
    b.vehicle_set_speed("v0", 5.0);
    b.simulation_step();
    let expected = hex("12 c4 40 00000002 7630 0b 4014000000000000 \
         0a 02 0000000000000000");
    assert_eq!(commands(&b), &expected[..]);
}

#[test]
fn golden_getters() {
    let mut b = Batch::new();
    b.vehicle_speed("v0");
    b.simulation_time();
    b.lane_shape("L");
    let expected = hex("09 a4 40 00000002 7630 \
         07 ab 66 00000000 \
         08 a3 4e 00000001 4c");
    assert_eq!(commands(&b), &expected[..]);
}

#[test]
fn golden_vehicle_setters() {
    let mut b = Batch::new();
    b.vehicle_set_acceleration("a", 0.5, 0.1);
    let acc = hex("1f c4 72 00000001 61 0f 00000002 0b 3fe0000000000000 0b 3fb999999999999a");
    assert_eq!(commands(&b), &acc[..]);

    b.clear();
    b.vehicle_change_sublane("a", -0.1);
    b.vehicle_set_speed_mode("a", 32);
    b.vehicle_set_lane_change_mode("a", 0);
    b.vehicle_set_color("a", Color::rgb(1, 2, 3));
    b.vehicle_remove("a", RemoveReason::Vaporized);
    let expected = hex("11 c4 15 00000001 61 0b bfb999999999999a \
         0d c4 b3 00000001 61 09 00000020 \
         0d c4 b6 00000001 61 09 00000000 \
         0d c4 45 00000001 61 11 010203ff \
         0a c4 81 00000001 61 08 03");
    assert_eq!(commands(&b), &expected[..]);

    b.clear();
    b.vehicle_slow_down("a", 3.0, 2.0);
    b.vehicle_set_route("a", &["e1", "e2"]);
    b.vehicle_set_route_id("a", "r");
    b.vehicle_set_max_speed("a", 10.0);
    let expected = hex(
        "1f c4 14 00000001 61 0f 00000002 0b 4008000000000000 0b 4000000000000000 \
         19 c4 57 00000001 61 0e 00000002 00000002 6531 00000002 6532 \
         0e c4 53 00000001 61 0c 00000001 72 \
         11 c4 41 00000001 61 0b 4024000000000000",
    );
    assert_eq!(commands(&b), &expected[..]);
}

#[test]
fn golden_move_to_xy_and_add_full() {
    let mut b = Batch::new();
    b.vehicle_move_to_xy("a", &MoveToXY::to(1.0, 2.0, 2));
    let expected = hex("34 c4 b4 00000001 61 0f 00000006 \
         0c 00000000 \
         09 ffffffff \
         0b 3ff0000000000000 \
         0b 4000000000000000 \
         0b c1d0000000000000 \
         08 02");
    assert_eq!(commands(&b), &expected[..]);

    b.clear();
    b.vehicle_add("a", &VehicleSpec::on_route("r"));
    let bytes = commands(&b);
    // 1-byte length, ADD_FULL, "a", compound of 14, first item the route id "r".
    assert_eq!(
        &bytes[1..19],
        &hex("c4 85 00000001 61 0f 0000000e 0c 00000001 72")[..]
    );
    assert_eq!(bytes[0] as usize, bytes.len());
    // The last two items: personCapacity 0, personNumber 0.
    assert_eq!(
        &bytes[bytes.len() - 10..],
        &hex("09 00000000 09 00000000")[..]
    );
}

#[test]
fn golden_subscriptions_route_gui_and_version() {
    let mut b = Batch::new();
    b.subscribe(Domain::Vehicle, "v", &[vv::SPEED, vv::POSITION]);
    b.subscribe_context(&ContextSubscription::vehicles_around(
        "v",
        50.0,
        &[vv::SPEED],
    ));
    b.route_add("r", &["e"]);
    b.gui_track_vehicle("View #0", "v");
    b.get_version();
    let expected = hex(
        "1a d4 c1d0000000000000 c1d0000000000000 00000001 76 02 40 42 \
         22 84 c1d0000000000000 c1d0000000000000 00000001 76 a4 4049000000000000 01 40 \
         12 c6 80 00000001 72 0e 00000001 00000001 65 \
         14 cc a6 00000007 566965772023 30 0c 00000001 76 \
         02 00",
    );
    assert_eq!(commands(&b), &expected[..]);
}

#[test]
fn long_commands_use_the_extended_length() {
    let mut b = Batch::new();
    let edges: Vec<String> = (0..40).map(|i| format!("edge{i:02}")).collect();
    b.route_add("r", &edges);
    let bytes = commands(&b);
    assert_eq!(bytes[0], 0);
    let len = i32::from_be_bytes(bytes[1..5].try_into().unwrap()) as usize;
    assert_eq!(len, bytes.len());
    assert_eq!(bytes[5], 0xc6);
}

// ---- golden bytes: replies ---------------------------------------------------------------------

/// Frames a reply body: the 4-byte total length, then the body.
fn framed(body: &[u8]) -> Vec<u8> {
    let mut out = ((body.len() + 4) as u32).to_be_bytes().to_vec();
    out.extend(body);
    out
}

/// The reply to speed("v0"), speed("nope") (an error), position("v0").
fn getters_reply() -> Vec<u8> {
    let mut msg = hex("07 a4 00 00000000 \
         12 b4 40 00000002 7630 0b 4024000000000000 \
         22 a4 ff 0000001b");
    msg.extend_from_slice(b"Vehicle 'nope' is not known");
    msg.extend(hex("07 a4 00 00000000 \
         1a b4 42 00000002 7630 01 3ff0000000000000 4000000000000000"));
    framed(&msg)
}

/// The reply to a step with a variable subscription block (v0: speed 10, lane index 1)
/// and a context block (ego e: e's speed 1, n's speed an error "oops").
fn step_blocks_reply() -> Vec<u8> {
    let var_block = hex("00 0000001f e4 00000002 7630 02 \
         40 00 0b 4024000000000000 \
         52 00 09 00000001");
    let ctx_block = hex("00 00000031 94 00000001 65 a4 01 00000002 \
         00000001 65 40 00 0b 3ff0000000000000 \
         00000001 6e 40 ff 0c 00000004 6f6f7073");
    let mut msg = hex("07 02 00 00000000 00000002");
    msg.extend(&var_block);
    msg.extend(&ctx_block);
    framed(&msg)
}

#[test]
fn golden_reply_of_set_and_step() {
    // TRACI.md §2: 00000016 | 07 c4 00 00000000 | 07 02 00 00000000 | 00000000
    let mut b = Batch::new();
    let set = b.vehicle_set_speed("v0", 5.0);
    let step = b.simulation_step();
    let mut store = SubscriptionStore::new();
    let reply = b
        .decode_reply(
            &hex("00000016 07c40000000000 07020000000000 00000000"),
            &mut store,
        )
        .unwrap();
    reply.get(set).unwrap();
    reply.get(step).unwrap();
    assert_eq!(store.steps(), 1);
}

#[test]
fn golden_reply_of_getters_with_an_error_in_the_middle() {
    let mut b = Batch::new();
    let speed = b.vehicle_speed("v0");
    let bad = b.vehicle_speed("nope");
    let pos = b.vehicle_position("v0");
    let framed = getters_reply();
    let mut store = SubscriptionStore::new();
    let reply = b.decode_reply(&framed, &mut store).unwrap();
    assert_eq!(reply.get(speed).unwrap(), 10.0);
    match reply.get(bad).unwrap_err() {
        TraciError::CommandFailed { index, message, .. } => {
            assert_eq!(index, 1);
            assert_eq!(message, "Vehicle 'nope' is not known");
        }
        e => panic!("{e}"),
    }
    assert_eq!(reply.get(pos).unwrap(), Position2D { x: 1.0, y: 2.0 });

    // Trailing junk after the last command is rejected, not ignored.
    let mut junk = framed.clone();
    junk.extend([0xde, 0xad]);
    junk[0..4].copy_from_slice(&((framed.len() + 2) as u32).to_be_bytes());
    let err = b.decode_reply(&junk, &mut store).unwrap_err();
    assert!(err.to_string().contains("trailing"), "{err}");
}

#[test]
fn golden_step_reply_with_variable_and_context_blocks() {
    let mut b = Batch::new();
    let step = b.simulation_step();
    let framed = step_blocks_reply();
    let mut store = SubscriptionStore::new();
    b.decode_reply(&framed, &mut store)
        .unwrap()
        .get(step)
        .unwrap();
    assert_eq!(store.get(vehicle::SPEED, "v0").unwrap(), Some(10.0));
    assert_eq!(store.get(vehicle::LANE_INDEX, "v0").unwrap(), Some(1));
    assert_eq!(store.get(vehicle::ANGLE, "v0").unwrap(), None);
    let ctx = store.context(Domain::Vehicle, "e").unwrap();
    assert_eq!(ctx.object_ids().collect::<Vec<_>>(), vec!["e", "n"]);
    assert_eq!(ctx.get(vehicle::SPEED, "e").unwrap(), Some(1.0));
    assert!(
        matches!(ctx.get(vehicle::SPEED, "n"), Err(TraciError::SubscriptionVariable { ref message, .. }) if message == "oops")
    );

    // The next step without blocks empties the store.
    let empty = hex("0000000f 07 02 00 00000000 00000000");
    b.decode_reply(&empty, &mut store).unwrap();
    assert!(!store.contains(Domain::Vehicle, "v0"));
    assert!(store.context(Domain::Vehicle, "e").is_none());
}

#[test]
fn golden_command_with_trailing_junk_reads_exactly_one_command() {
    let bytes = hex("07 c4 00 00000000 ff ff ff");
    let mut r = Reader::new(&bytes);
    let cmd = r.command().unwrap();
    let status = Status::decode(cmd).unwrap();
    assert_eq!(status.command, 0xc4);
    assert_eq!(status.description, "");
    assert_eq!(r.rest(), &[0xff, 0xff, 0xff]);
    // A value with junk behind it is an error for decode_exact.
    assert!(matches!(
        decode_exact::<f64>(&hex("0b 4024000000000000 00")),
        Err(WireError::TrailingBytes { .. })
    ));
    // An unknown type tag is named.
    assert_eq!(
        decode_exact::<Value>(&[0x05]),
        Err(WireError::Unknown {
            what: "type tag",
            value: 5
        })
    );
    // A wrong type is named.
    assert!(matches!(
        decode_exact::<f64>(&hex("09 00000001")),
        Err(WireError::UnexpectedType { .. })
    ));
}

// ---- properties ----------------------------------------------------------------------------

/// Doubles: ordinary and extreme ones, SUMO's INVALID_DOUBLE, both zeros, infinities, NaN,
/// subnormals (any bit pattern).
fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e12..1e12f64,
        Just(0.0),
        Just(-0.0),
        Just(INVALID_DOUBLE),
        Just(f64::MAX),
        Just(f64::MIN_POSITIVE / 4.0),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(f64::NAN),
        any::<u64>().prop_map(f64::from_bits),
    ]
}

/// Strings of any Unicode scalar values (up to 4 bytes each in UTF-8), control characters
/// and NUL included.
fn ident() -> impl Strategy<Value = String> {
    prop::collection::vec(any::<char>(), 0..12).prop_map(String::from_iter)
}

/// A value as a list of tokens in which every double is its bit pattern, so that two values
/// compare equal only when they are bit for bit the same (`==` says -0.0 == 0.0 and
/// NaN != NaN).
fn bits(v: &Value) -> Vec<String> {
    fn f(x: f64) -> String {
        format!("{:016x}", x.to_bits())
    }
    let mut out = vec![format!("{:?}", v.tag())];
    match v {
        Value::LonLat(p) => out.extend([f(p.lon), f(p.lat)]),
        Value::Position2D(p) => out.extend([f(p.x), f(p.y)]),
        Value::LonLatAlt(p) => out.extend([f(p.lon), f(p.lat), f(p.alt)]),
        Value::Position3D(p) => out.extend([f(p.x), f(p.y), f(p.z)]),
        Value::RoadMapPosition(p) => out.extend([
            format!("{:?}", p.edge_id),
            f(p.pos),
            p.lane_index.to_string(),
        ]),
        Value::Polygon(p) => out.extend(p.0.iter().flat_map(|q| [f(q.x), f(q.y)])),
        Value::UByte(x) => out.push(x.to_string()),
        Value::Byte(x) => out.push(x.to_string()),
        Value::Int(x) => out.push(x.to_string()),
        Value::Double(x) => out.push(f(*x)),
        Value::String(x) => out.push(format!("{x:?}")),
        Value::StringList(x) => out.extend(x.iter().map(|s| format!("{s:?}"))),
        Value::DoubleList(x) => out.extend(x.iter().map(|&d| f(d))),
        Value::Color(c) => out.push(format!("{c:?}")),
        Value::Compound(items) => {
            out.push(items.len().to_string());
            for i in items {
                out.extend(bits(i));
            }
        }
    }
    out
}

fn value() -> impl Strategy<Value = Value> {
    let leaf =
        prop_oneof![
            (finite(), finite()).prop_map(|(lon, lat)| Value::LonLat(LonLat { lon, lat })),
            (finite(), finite()).prop_map(|(x, y)| Value::Position2D(Position2D { x, y })),
            (finite(), finite(), finite())
                .prop_map(|(lon, lat, alt)| Value::LonLatAlt(LonLatAlt { lon, lat, alt })),
            (finite(), finite(), finite()).prop_map(|(x, y, z)| Value::Position3D(Position3D {
                x,
                y,
                z
            })),
            (ident(), finite(), any::<u8>()).prop_map(|(edge_id, pos, lane_index)| {
                Value::RoadMapPosition(RoadMapPosition {
                    edge_id,
                    pos,
                    lane_index,
                })
            }),
            prop::collection::vec((finite(), finite()), 0..300).prop_map(|v| {
                Value::Polygon(Polygon(
                    v.into_iter().map(|(x, y)| Position2D { x, y }).collect(),
                ))
            }),
            any::<u8>().prop_map(Value::UByte),
            any::<i8>().prop_map(Value::Byte),
            any::<i32>().prop_map(Value::Int),
            finite().prop_map(Value::Double),
            ident().prop_map(Value::String),
            prop::collection::vec(ident(), 0..6).prop_map(Value::StringList),
            prop::collection::vec(finite(), 0..6).prop_map(Value::DoubleList),
            any::<[u8; 4]>().prop_map(|[r, g, b, a]| Value::Color(Color { r, g, b, a })),
        ];
    leaf.prop_recursive(3, 24, 5, |inner| {
        prop::collection::vec(inner, 0..5).prop_map(Value::Compound)
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn values_round_trip(v in value()) {
        let mut buf = Vec::new();
        buf.put_value(&v);
        // Bit for bit: the sign of a zero, NaN and every string byte survive.
        let back = decode_exact::<Value>(&buf).unwrap();
        prop_assert_eq!(bits(&back), bits(&v));
        // skip_value consumes exactly the same bytes.
        let mut r = Reader::new(&buf);
        r.skip_value().unwrap();
        prop_assert!(r.is_empty());
    }

    #[test]
    fn every_prefix_of_a_value_is_incomplete(v in value(), cut in any::<prop::sample::Index>()) {
        let mut buf = Vec::new();
        buf.put_value(&v);
        let k = cut.index(buf.len());
        let prefix = &buf[..k];
        prop_assert!(matches!(Reader::new(prefix).value(), Err(WireError::Incomplete { .. })), "prefix {k} of {}", buf.len());
        prop_assert!(matches!(Reader::new(prefix).skip_value(), Err(WireError::Incomplete { .. })), "skip of prefix {}", k);
    }

    #[test]
    fn messages_round_trip_and_split_anywhere(
        cmds in prop::collection::vec((any::<u8>(), prop::collection::vec(any::<u8>(), 0..400)), 1..5),
        cut in any::<prop::sample::Index>(),
    ) {
        let mut buf = Vec::new();
        let start = begin_message(&mut buf);
        for (id, payload) in &cmds {
            write_command(&mut buf, *id, |b| b.extend_from_slice(payload));
        }
        finish_message(&mut buf, start).unwrap();
        let (body, total) = split_message(&buf).unwrap();
        prop_assert_eq!(total, buf.len());
        let mut r = Reader::new(body);
        for (id, payload) in &cmds {
            let c = r.command().unwrap();
            prop_assert_eq!(c.id, *id);
            prop_assert_eq!(c.payload, &payload[..]);
        }
        prop_assert!(r.is_empty());
        let k = cut.index(buf.len());
        prop_assert!(matches!(split_message(&buf[..k]), Err(WireError::Incomplete { .. })), "split at {}", k);
    }

    #[test]
    fn a_truncated_reply_is_an_error_never_a_panic(cut in any::<prop::sample::Index>()) {
        let mut b = Batch::new();
        b.simulation_step();
        let mut msg = hex("07 02 00 00000000 00000001 00 0000001f e4 00000002 7630 02 40 00 0b 4024000000000000 52 00 09 00000001");
        let mut framed = ((msg.len() + 4) as u32).to_be_bytes().to_vec();
        framed.append(&mut msg);
        let k = cut.index(framed.len());
        let mut store = SubscriptionStore::new();
        prop_assert!(b.decode_reply(&framed[..k], &mut store).is_err());
        // Lying about the length (the body is cut but the header says complete) is an error too.
        let mut lie = framed[..k.max(4)].to_vec();
        let n = lie.len() as u32;
        lie[0..4].copy_from_slice(&n.to_be_bytes());
        prop_assert!(b.decode_reply(&lie, &mut store).is_err());
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let _ = Reader::new(&bytes).value();
        let _ = Reader::new(&bytes).skip_value();
        let _ = Reader::new(&bytes).command();
        let mut b = Batch::new();
        b.vehicle_speed("v0");
        b.subscribe(Domain::Vehicle, "v0", &[0x40]);
        b.get_version();
        b.simulation_step();
        let mut store = SubscriptionStore::new();
        let mut framed = ((bytes.len() + 4) as u32).to_be_bytes().to_vec();
        framed.extend(&bytes);
        let _ = b.decode_reply(&framed, &mut store);
    }
}

/// Reads every result of a decoded reply (each decodes or errs).
type ReadAll = Box<dyn Fn(&BatchReply<'_>)>;

/// A golden reply (getters with an error, a step with subscription blocks, set + step),
/// the batch that asked for it and a reader of its results.
fn golden(which: usize) -> (Batch, Vec<u8>, ReadAll) {
    let mut b = Batch::new();
    match which {
        0 => {
            let speed = b.vehicle_speed("v0");
            let bad = b.vehicle_speed("nope");
            let pos = b.vehicle_position("v0");
            let read: ReadAll = Box::new(move |r| {
                let _ = (r.get(speed), r.get(bad), r.get(pos));
            });
            (b, getters_reply(), read)
        }
        1 => {
            let step = b.simulation_step();
            let read: ReadAll = Box::new(move |r| {
                let _ = r.get(step);
            });
            (b, step_blocks_reply(), read)
        }
        _ => {
            let set = b.vehicle_set_speed("v0", 5.0);
            let step = b.simulation_step();
            let read: ReadAll = Box::new(move |r| {
                let _ = (r.get(set), r.get(step));
            });
            let reply = hex("00000016 07c40000000000 07020000000000 00000000");
            (b, reply, read)
        }
    }
}

/// One edit of a reply's bytes.
#[derive(Debug, Clone)]
enum Edit {
    Replace(prop::sample::Index, u8),
    Insert(prop::sample::Index, u8),
    Delete(prop::sample::Index),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (any::<prop::sample::Index>(), any::<u8>()).prop_map(|(i, b)| Edit::Replace(i, b)),
        1 => (any::<prop::sample::Index>(), any::<u8>()).prop_map(|(i, b)| Edit::Insert(i, b)),
        1 => any::<prop::sample::Index>().prop_map(Edit::Delete),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2048, ..ProptestConfig::default() })]

    /// Golden replies with a few bytes replaced, inserted or deleted after the length
    /// header (which is then fixed up, so decoding gets past the framing and into the
    /// statuses, results and subscription blocks): decoding never panics, every result
    /// decodes or errs, and a reply that fails leaves nothing of itself in the store.
    #[test]
    fn edited_golden_replies_never_panic(
        which in 0usize..3,
        edits in prop::collection::vec(edit(), 1..4),
        fix_length in prop::bool::weighted(0.9),
    ) {
        let (mut b, mut bytes, read_all) = golden(which);
        for e in &edits {
            match e {
                Edit::Replace(i, v) => {
                    let k = 4 + i.index(bytes.len() - 4);
                    bytes[k] = *v;
                }
                Edit::Insert(i, v) => {
                    let k = 4 + i.index(bytes.len() - 3);
                    bytes.insert(k, *v);
                }
                Edit::Delete(i) if bytes.len() > 5 => {
                    let k = 4 + i.index(bytes.len() - 4);
                    bytes.remove(k);
                }
                Edit::Delete(_) => {}
            }
        }
        if fix_length {
            let n = bytes.len() as u32;
            bytes[0..4].copy_from_slice(&n.to_be_bytes());
        }
        let mut store = SubscriptionStore::new();
        match b.decode_reply(&bytes, &mut store) {
            Ok(reply) => {
                let _ = reply.check();
                read_all(&reply);
            }
            Err(_) => {
                prop_assert!(!store.contains(Domain::Vehicle, "v0"));
                prop_assert!(store.context(Domain::Vehicle, "e").is_none());
            }
        }
    }
}
