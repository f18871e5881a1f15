use super::*;

fn framed<T: Serialize>(message: &T) -> Vec<u8> {
    let mut bytes = Vec::new();
    write_frame(&mut bytes, message).unwrap();
    bytes
}

#[test]
fn every_kind_of_message_survives_a_frame() {
    let requests = [
        Request::Open(Box::new(Open {
            version: VERSION,
            token: Some("secret".into()),
            name: "plant".into(),
            fmu: Source::Archive(vec![0x50, 0x4b, 3, 4]),
            sizes: vec![("n".into(), 3)],
            choice: "any".into(),
            wants_event_mode: true,
            logging: false,
            log_level: 3,
        })),
        Request::Call(Call::SetString {
            vrs: vec![1, 2],
            values: vec!["a".into(), "é".into()],
            t: 0.5,
        }),
        Request::Call(Call::DirectionalDerivative {
            unknowns: vec![7],
            knowns: vec![1, 2],
            seed: vec![1.0, f64::NAN],
            t: 1e-300,
        }),
        Request::Call(Call::Reset),
        Request::Close,
    ];
    for request in requests {
        let bytes = framed(&request);
        let back: Request = decode(&read_frame(&mut bytes.as_slice()).unwrap()).unwrap();
        // NaN is not equal to itself: compare the encodings.
        assert_eq!(framed(&back), bytes);
    }
    let reply = Reply::Stepped(Stepped {
        event_handling_needed: true,
        terminate: false,
        early_return: true,
        last_successful_time: 0.25,
        then: Some(vec![1.5]),
    });
    let bytes = framed(&reply);
    assert_eq!(
        decode::<Reply>(&read_frame(&mut bytes.as_slice()).unwrap()).unwrap(),
        reply
    );
}

#[test]
fn frames_follow_each_other_and_an_empty_stream_is_closed() {
    let mut bytes = framed(&Reply::Done);
    bytes.extend(framed(&Reply::Reals(vec![1.0, 2.0])));
    let mut input = bytes.as_slice();
    assert_eq!(
        decode::<Reply>(&read_frame(&mut input).unwrap()),
        Ok(Reply::Done)
    );
    assert_eq!(
        decode::<Reply>(&read_frame(&mut input).unwrap()),
        Ok(Reply::Reals(vec![1.0, 2.0]))
    );
    assert_eq!(read_frame(&mut input), Err(ChannelError::Closed));
}

#[test]
fn a_truncated_frame_is_malformed() {
    let bytes = framed(&Reply::Reals(vec![1.0, 2.0, 3.0]));
    for cut in 1..bytes.len() {
        match read_frame(&mut &bytes[..cut]) {
            Err(ChannelError::Malformed(why)) => {
                assert!(
                    why.contains("truncated") || why.contains("ended after"),
                    "{why}"
                )
            }
            other => panic!("cut at {cut}: {other:?}"),
        }
    }
}

#[test]
fn an_oversized_length_is_refused_before_anything_is_read_or_allocated() {
    let mut bytes = u32::MAX.to_le_bytes().to_vec();
    bytes.extend([0u8; 16]);
    let Err(ChannelError::Malformed(why)) = read_frame(&mut bytes.as_slice()) else {
        panic!("an oversized frame was read");
    };
    assert!(why.contains("longer than"), "{why}");
}

#[test]
fn a_claimed_length_that_does_not_arrive_allocates_only_what_came() {
    // A peer claims 1 GiB (the limit) and sends 10 bytes: the read ends with what came.
    let mut bytes = (MAX_FRAME as u32).to_le_bytes().to_vec();
    bytes.extend([7u8; 10]);
    let Err(ChannelError::Malformed(why)) = read_frame(&mut bytes.as_slice()) else {
        panic!("a short frame was accepted");
    };
    assert!(why.contains("ended after 10"), "{why}");
}

#[test]
fn a_garbled_or_padded_message_is_malformed_not_a_panic() {
    // A variant index beyond the enum, a count beyond the bytes, a string that is not UTF-8.
    let garbled: [&[u8]; 4] = [
        &[200],
        &[2, 0xff, 0xff, 0xff, 0xff, 0x0f],
        &[5, 1, 2, 0xc3, 0x28],
        &[],
    ];
    for bytes in garbled {
        assert!(
            matches!(decode::<Reply>(bytes), Err(ChannelError::Malformed(_))),
            "{bytes:?}"
        );
    }
    let mut padded = postcard::to_allocvec(&Reply::Done).unwrap();
    padded.push(0);
    let Err(ChannelError::Malformed(why)) = decode::<Reply>(&padded) else {
        panic!("trailing bytes accepted");
    };
    assert!(why.contains("after the message"), "{why}");
}

#[test]
fn a_huge_claimed_count_inside_a_small_frame_fails_without_allocating_it() {
    // Reals with a count of 2^60 in a 12-byte message: postcard reads element by element and
    // runs out of bytes; serde caps what it reserves up front.
    let mut bytes = vec![2u8];
    let mut count: u64 = 1 << 60;
    while count >= 0x80 {
        bytes.push((count as u8 & 0x7f) | 0x80);
        count >>= 7;
    }
    bytes.push(count as u8);
    bytes.extend([0u8; 3]);
    assert!(matches!(
        decode::<Reply>(&bytes),
        Err(ChannelError::Malformed(_))
    ));
}

#[test]
fn every_call_names_its_function_in_both_versions() {
    let calls = [
        (
            Call::DoStep2 {
                t: 0.0,
                h: 0.1,
                then_read: vec![],
            },
            "fmi2DoStep",
            "fmi2DoStep",
        ),
        (
            Call::GetReal {
                vrs: vec![],
                t: 1.0,
            },
            "fmi2GetReal",
            "fmi3GetFloat64",
        ),
        (
            Call::UpdateDiscreteStates { t: 1.0 },
            "fmi2NewDiscreteStates",
            "fmi3UpdateDiscreteStates",
        ),
    ];
    for (call, two, three) in calls {
        assert_eq!(call.function(false), two);
        assert_eq!(call.function(true), three);
        assert!(call.time().is_some());
    }
    assert_eq!(Call::Reset.time(), None);
}
