//! Replays the protocol decoder's committed corpus without instrumentation (part of the test
//! command): no input panics, and the corpus decodes requests and replies and refuses garbage.
//! `COSIM_WRITE_SEEDS=1` writes the seeds (one stream of every message kind each way, and cut and
//! garbled copies) into the corpus folder.

use cosim::execution::isolated::protocol::{
    Call, Open, Reply, Request, Source, Stepped, VERSION, write_frame,
};
use fuzz_harness::protocol::{ProtocolReach, run_protocol};
use std::path::PathBuf;

fn corpus() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus/protocol")
}

fn stream(mode: u8, frames: &[Vec<u8>]) -> Vec<u8> {
    let mut bytes = vec![mode];
    for f in frames {
        bytes.extend_from_slice(f);
    }
    bytes
}

fn framed<T: serde::Serialize>(message: &T) -> Vec<u8> {
    let mut bytes = Vec::new();
    write_frame(&mut bytes, message).unwrap();
    bytes
}

fn seeds() -> Vec<Vec<u8>> {
    let requests = [
        Request::Open(Box::new(Open {
            version: VERSION,
            token: Some("token".into()),
            name: "plant".into(),
            fmu: Source::Path("/tmp/SpherePlant.fmu".into()),
            sizes: vec![("n".into(), 2)],
            choice: "any".into(),
            wants_event_mode: false,
            logging: true,
            log_level: 3,
        })),
        Request::Call(Call::SetReal {
            vrs: vec![4, 5],
            values: vec![0.5, -1.0],
            t: 0.01,
        }),
        Request::Call(Call::DoStep2 {
            t: 0.01,
            h: 0.01,
            then_read: vec![0, 1, 2, 3],
        }),
        Request::Call(Call::GetString {
            vrs: vec![9],
            t: 1.0,
        }),
        Request::Call(Call::SetString {
            vrs: vec![9],
            values: vec!["text".into()],
            t: 1.0,
        }),
        Request::Call(Call::DirectionalDerivative {
            unknowns: vec![1],
            knowns: vec![0],
            seed: vec![1.0],
            t: 0.0,
        }),
        Request::Call(Call::Terminate { t: 2.0 }),
        Request::Close,
    ];
    let replies = [
        Reply::Opened {
            model_identifier: "SpherePlant".into(),
            directional_derivatives: false,
            fmu_state: true,
        },
        Reply::Done,
        Reply::Stepped2(Some(vec![1.0, 2.0, 3.0, 4.0])),
        Reply::Stepped(Stepped {
            event_handling_needed: false,
            terminate: false,
            early_return: false,
            last_successful_time: 0.02,
            then: None,
        }),
        Reply::Strings(vec!["a".into(), String::new()]),
        Reply::Log {
            level: 2,
            target: "plant".into(),
            message: "about to crash".into(),
        },
        Reply::Failed("plant (SpherePlant): fmi2DoStep at t = 1 returned fmi2Error".into()),
        Reply::Terminated {
            instance: "plant".into(),
            time: 1.0,
            how: "terminateSimulation from fmi3DoStep".into(),
        },
    ];
    let requests: Vec<Vec<u8>> = requests.iter().map(framed).collect();
    let replies: Vec<Vec<u8>> = replies.iter().map(framed).collect();
    let mut seeds = vec![stream(0, &requests), stream(1, &replies)];
    for (k, r) in requests.iter().enumerate() {
        seeds.push(stream(0, std::slice::from_ref(r)));
        // Cut in the middle, and a byte flipped past the length.
        seeds.push(stream(0, &[r[..r.len() / 2].to_vec()]));
        let mut garbled = r.clone();
        garbled[4 + k % (r.len() - 4)] ^= 0xa5;
        seeds.push(stream(0, &[garbled]));
    }
    for r in &replies {
        seeds.push(stream(1, std::slice::from_ref(r)));
    }
    // A length beyond the limit, and one far beyond the bytes that follow.
    seeds.push(vec![1, 0xff, 0xff, 0xff, 0xff, 1, 2, 3]);
    seeds.push(vec![0, 0, 0, 0, 0x3f, 7, 7]);
    seeds
}

#[test]
fn protocol_corpus_replays_cleanly_and_reaches_both_directions() {
    if std::env::var_os("COSIM_WRITE_SEEDS").is_some() {
        std::fs::create_dir_all(corpus()).unwrap();
        for (k, seed) in seeds().iter().enumerate() {
            std::fs::write(corpus().join(format!("seed-{k:02}")), seed).unwrap();
        }
    }
    let mut reach = ProtocolReach::default();
    let mut inputs = 0;
    for entry in std::fs::read_dir(corpus()).unwrap() {
        run_protocol(&std::fs::read(entry.unwrap().path()).unwrap(), &mut reach);
        inputs += 1;
    }
    // The seeds themselves, as they are made now (the committed ones may be older).
    for seed in seeds() {
        run_protocol(&seed, &mut reach);
    }
    println!("{inputs} inputs: {reach:?}");
    assert!(inputs >= 20, "corpus has only {inputs} inputs");
    assert!(
        reach.requests >= 8 && reach.replies >= 8 && reach.refused >= 10,
        "{reach:?}"
    );
}
