use super::*;
use std::os::fd::OwnedFd;

/// A master's and a worker's ends over one region and two pipes, as `spawn` sets them up.
fn pair(spin: Spin) -> ((RingReader, RingWriter), (RingReader, RingWriter)) {
    let region = Arc::new(Region::create().unwrap());
    let worker_region = Arc::new(Region::open(region.fd().try_clone_to_owned().unwrap()).unwrap());
    let (to_worker_read, to_worker_write) = pipe();
    let (to_master_read, to_master_write) = pipe();
    let master = ends(
        region,
        Bells::new(to_master_read, to_worker_write),
        true,
        spin,
    );
    let worker = ends(
        worker_region,
        Bells::new(to_worker_read, to_master_write),
        false,
        spin,
    );
    (master, worker)
}

fn pipe() -> (OwnedFd, OwnedFd) {
    rustix::pipe::pipe().unwrap()
}

#[test]
fn bytes_stream_through_both_rings_beyond_their_capacity_with_and_without_spinning() {
    // One thread per side, as the proxy and the worker use them: each side's reader and writer
    // sleep on the same doorbell, in turn.
    let length = 3 * CAPACITY + 17;
    let pattern = |i: usize| (i * 7 % 251) as u8;
    for spin in [Spin::DEFAULT, Spin::NONE] {
        let ((mut from_worker, mut to_worker), (mut from_master, mut to_master)) = pair(spin);
        // The worker reads it all, then sends it back.
        let echo = std::thread::spawn(move || {
            let mut got = vec![0u8; length];
            from_master.read_exact(&mut got).unwrap();
            to_master.write_all(&got).unwrap();
        });
        let sent: Vec<u8> = (0..length).map(pattern).collect();
        to_worker.write_all(&sent).unwrap();
        let mut back = Vec::new();
        let mut buf = vec![0u8; 7000];
        while back.len() < length {
            let n = from_worker.read(&mut buf).unwrap();
            assert!(n > 0);
            back.extend_from_slice(&buf[..n]);
        }
        echo.join().unwrap();
        assert_eq!(back, sent);
    }
}

#[test]
fn a_reader_waits_no_longer_than_its_deadline() {
    let ((mut from_worker, _to_worker), _worker) = pair(Spin::DEFAULT);
    from_worker.until = Some(Instant::now() + Duration::from_millis(30));
    let start = Instant::now();
    let e = from_worker.read(&mut [0u8; 8]).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::TimedOut);
    assert!(start.elapsed() >= Duration::from_millis(30));
}

#[test]
fn a_peer_that_is_gone_ends_the_stream_after_what_it_sent() {
    let ((mut from_worker, _to_worker), (from_master, mut to_master)) = pair(Spin::NONE);
    to_master.write_all(b"last words").unwrap();
    drop((from_master, to_master));
    let mut got = Vec::new();
    from_worker.read_to_end(&mut got).unwrap();
    assert_eq!(got, b"last words");
}

#[test]
fn positions_a_peer_scribbled_over_are_an_error_not_a_read_out_of_bounds() {
    let ((mut from_worker, _to_worker), _worker) = pair(Spin::NONE);
    let region = from_worker.end.region.clone();
    let c = region.control(from_worker.end.ring);
    c.writer
        .position
        .store(CAPACITY as u64 * 5, Ordering::SeqCst);
    let e = from_worker.read(&mut [0u8; 8]).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
    c.writer.position.store(3, Ordering::SeqCst);
    c.reader.position.store(9, Ordering::SeqCst);
    assert!(from_worker.read(&mut [0u8; 8]).is_err());
}

#[test]
fn a_region_of_the_wrong_size_or_kind_is_refused() {
    let fd = memfd_create("not-a-ring", MemfdFlags::CLOEXEC).unwrap();
    ftruncate(&fd, 4096).unwrap();
    assert!(Region::open(fd).is_err());
    let fd = memfd_create("zeroed", MemfdFlags::CLOEXEC).unwrap();
    ftruncate(&fd, LENGTH as u64).unwrap();
    let Err(e) = Region::open(fd) else {
        panic!("a zeroed region was taken for a worker's");
    };
    assert!(e.to_string().contains("not a cosim worker's"), "{e}");
}

#[test]
#[ignore]
fn round_trip_latency() {
    let ((mut from_worker, mut to_worker), (mut from_master, mut to_master)) = pair(Spin {
        busy: Duration::from_millis(10),
        yielding: Duration::ZERO,
    });
    let n = 100_000;
    let echo = std::thread::spawn(move || {
        let mut b = [0u8; 8];
        for _ in 0..n {
            from_master.read_exact(&mut b).unwrap();
            to_master.write_all(&b).unwrap();
        }
    });
    let start = Instant::now();
    let mut b = [0u8; 8];
    for _ in 0..n {
        to_worker.write_all(&b).unwrap();
        from_worker.read_exact(&mut b).unwrap();
    }
    eprintln!(
        "{} ns per round trip",
        start.elapsed().as_nanos() / n as u128
    );
    echo.join().unwrap();
}
