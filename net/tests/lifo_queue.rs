//! The patched `zenoh_sync::LifoQueue` (vendor/zenoh-sync, PATCH.md) notifies a
//! waiter only when one waits: these tests check that a waiting `pull` or `push` is
//! still woken, and that nothing is lost with many threads on both sides. Every wait
//! has a deadline, so a lost wake-up fails the test instead of hanging it.

use std::sync::mpsc;
use std::sync::Arc;
use std::thread;
use std::time::Duration;

use zenoh_sync::LifoQueue;

const DEADLINE: Duration = Duration::from_secs(20);

#[test]
fn a_pull_waiting_on_an_empty_queue_is_woken_by_a_push() {
    for round in 0..200u32 {
        let q = Arc::new(LifoQueue::new(2));
        let (started_tx, started) = mpsc::channel();
        let (got_tx, got) = mpsc::channel();
        let q2 = Arc::clone(&q);
        thread::spawn(move || {
            let _ = started_tx.send(());
            let _ = got_tx.send(q2.pull());
        });
        started.recv_timeout(DEADLINE).expect("the puller started");
        // Whether the puller already waits or not, the push must reach it.
        if round % 2 == 0 {
            thread::sleep(Duration::from_millis(1));
        }
        assert!(
            q.try_push(round).is_none(),
            "round {round}: the queue had room"
        );
        let v = got
            .recv_timeout(DEADLINE)
            .unwrap_or_else(|_| panic!("round {round}: the waiting pull was never woken"));
        assert_eq!(v, round);
    }
}

#[test]
fn a_push_waiting_on_a_full_queue_is_woken_by_a_pull() {
    for round in 0..200u32 {
        let q = Arc::new(LifoQueue::new(1));
        q.push(round);
        let (done_tx, done) = mpsc::channel();
        let q2 = Arc::clone(&q);
        thread::spawn(move || {
            q2.push(round + 1);
            let _ = done_tx.send(());
        });
        if round % 2 == 0 {
            thread::sleep(Duration::from_millis(1));
        }
        // `try_pull` gives up if the pusher holds the lock just then.
        let first = q.try_pull().unwrap_or_else(|| q.pull());
        assert_eq!(first, round);
        done.recv_timeout(DEADLINE)
            .unwrap_or_else(|_| panic!("round {round}: the waiting push was never woken"));
        assert_eq!(q.pull(), round + 1);
    }
}

#[test]
fn many_producers_and_consumers_lose_nothing() {
    let (tx, rx) = mpsc::channel();
    thread::spawn(move || {
        let q = Arc::new(LifoQueue::new(4));
        let producers: Vec<_> = (0..4u64)
            .map(|p| {
                let q = Arc::clone(&q);
                thread::spawn(move || (0..20_000).for_each(|i| q.push(p * 20_000 + i)))
            })
            .collect();
        let consumers: Vec<_> = (0..4)
            .map(|_| {
                let q = Arc::clone(&q);
                thread::spawn(move || (0..20_000).map(|_| q.pull()).sum::<u64>())
            })
            .collect();
        producers.into_iter().for_each(|p| p.join().unwrap());
        let total: u64 = consumers.into_iter().map(|c| c.join().unwrap()).sum();
        let _ = tx.send(total);
    });
    let total = rx
        .recv_timeout(DEADLINE)
        .expect("4 producers and 4 consumers were not done in time (a lost wake-up)");
    assert_eq!(total, (0..80_000u64).sum::<u64>());
}
