//! One budget of threads for the whole process, sized to the machine.
//!
//! The report runs independent stages, and some stages run independent
//! simulations or fits; the book's chapters and pages are processed
//! independently too. Spawning a thread for every such piece would run many
//! more threads than there are cores. Here every parallel section draws
//! helper threads from one process-wide budget of `cores − 1`, and the
//! calling thread always works too: a section that finds the budget spent
//! (because it is nested in another, say) runs its pieces itself, so
//! nesting never waits for a thread and the process never runs more busy
//! threads than the machine has cores. Pieces are taken largest first from
//! a shared counter, so the threads finish close together.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A budget not yet sized.
const UNSIZED: usize = usize::MAX;

/// Helper threads that may still be started: `cores − 1` at first.
static SPARE: AtomicUsize = AtomicUsize::new(UNSIZED);

/// Takes up to `wanted` helpers from the budget; returns how many it got.
fn take(wanted: usize) -> usize {
    let _ = SPARE.compare_exchange(
        UNSIZED,
        std::thread::available_parallelism().map_or(1, |n| n.get()) - 1,
        Ordering::AcqRel,
        Ordering::Acquire,
    );
    let mut spare = SPARE.load(Ordering::Acquire);
    loop {
        let got = spare.min(wanted);
        match SPARE.compare_exchange_weak(spare, spare - got, Ordering::AcqRel, Ordering::Acquire) {
            Ok(_) => return got,
            Err(now) => spare = now,
        }
    }
}

/// Gives `n` helpers back to the budget, also when the section panics.
struct Taken(usize);

impl Drop for Taken {
    fn drop(&mut self) {
        SPARE.fetch_add(self.0, Ordering::AcqRel);
    }
}

/// `work` of every item, in the items' order, spread over the budget's
/// threads and the caller's; `size` estimates an item's work, and the
/// largest items are started first. A panic in `work` is resumed in the
/// caller once every thread of the section has stopped.
pub fn map<T: Sync, R: Send>(
    items: &[T],
    size: impl Fn(&T) -> usize,
    work: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let mut order: Vec<usize> = (0..items.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(size(&items[i])));
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<R>>> = Mutex::new((0..items.len()).map(|_| None).collect());
    let worker = || {
        while let Some(&i) = order.get(next.fetch_add(1, Ordering::Relaxed)) {
            let r = work(&items[i]);
            results.lock().unwrap_or_else(|p| p.into_inner())[i] = Some(r);
        }
    };
    let helpers = Taken(take(items.len().saturating_sub(1)));
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..helpers.0).map(|_| scope.spawn(worker)).collect();
        worker();
        for h in handles {
            if let Err(p) = h.join() {
                std::panic::resume_unwind(p);
            }
        }
    });
    drop(helpers);
    results
        .into_inner()
        .unwrap_or_else(|p| p.into_inner())
        .into_iter()
        .map(|r| r.expect("every item was worked"))
        .collect()
}

/// A piece of work of [`run`]: it leaves its result where it was told to.
pub type Task<'a> = Box<dyn FnOnce() + Send + 'a>;

/// Runs every task, as [`map`] does, with `sizes[i]` the estimated work of
/// `tasks[i]` (missing sizes count as 1). Tasks of different result types
/// each write into a slot of their own, e.g. an `Option` they borrow.
pub fn run(tasks: Vec<Task<'_>>, sizes: &[usize]) {
    let slots: Vec<Mutex<Option<Task<'_>>>> =
        tasks.into_iter().map(|t| Mutex::new(Some(t))).collect();
    let indices: Vec<usize> = (0..slots.len()).collect();
    map(
        &indices,
        |&i| sizes.get(i).copied().unwrap_or(1),
        |&i| {
            let task = slots[i].lock().unwrap_or_else(|p| p.into_inner()).take();
            if let Some(task) = task {
                task();
            }
        },
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_item_is_worked_once_and_the_results_keep_their_order() {
        let items: Vec<usize> = (0..37).map(|i| (i * 7919) % 101).collect();
        let calls = AtomicUsize::new(0);
        let out = map(
            &items,
            |&x| x,
            |&x| {
                calls.fetch_add(1, Ordering::Relaxed);
                x * 2
            },
        );
        assert_eq!(out, items.iter().map(|x| x * 2).collect::<Vec<_>>());
        assert_eq!(calls.into_inner(), items.len());
        assert!(map(&[] as &[usize], |&x| x, |&x| x).is_empty());
    }

    #[test]
    fn nested_sections_never_run_more_threads_than_cores() {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let (running, most) = (AtomicUsize::new(0), AtomicUsize::new(0));
        let leaf = |&k: &usize| {
            let now = running.fetch_add(1, Ordering::SeqCst) + 1;
            most.fetch_max(now, Ordering::SeqCst);
            std::thread::sleep(std::time::Duration::from_millis(2));
            running.fetch_sub(1, Ordering::SeqCst);
            k
        };
        let sums = map(
            &[10usize, 20, 30, 40],
            |&n| n,
            |&n| {
                map(&(0..n).collect::<Vec<_>>(), |_| 1, leaf)
                    .iter()
                    .sum::<usize>()
            },
        );
        assert_eq!(sums, [45, 190, 435, 780]);
        let most = most.into_inner();
        assert!(
            most <= cores,
            "{most} threads busy at once on {cores} cores"
        );
    }

    #[test]
    fn tasks_of_different_types_fill_their_own_slots() {
        let (mut a, mut b) = (None, None);
        run(
            vec![
                Box::new(|| a = Some(2.5_f64)),
                Box::new(|| b = Some("done".to_string())),
            ],
            &[1, 2],
        );
        assert_eq!((a, b.as_deref()), (Some(2.5), Some("done")));
    }

    #[test]
    fn a_panic_is_resumed_in_the_caller_with_its_message() {
        let caught = std::panic::catch_unwind(|| {
            map(
                &[1, 2, 3, 4],
                |&x| x,
                |&x| if x == 3 { panic!("three") } else { x },
            )
        })
        .expect_err("the panic reaches the caller");
        assert_eq!(caught.downcast_ref::<&str>(), Some(&"three"));
    }
}
