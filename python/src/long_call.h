// Long library calls from Python: off the GIL, with progress and interruption.
//
// Contract. runLong(progress, work) runs work(report) on a worker thread while
// the calling Python thread waits with the GIL released, so other Python
// threads run meanwhile (and several calls can voxelize at once). The library
// may call `report` from any of its threads; each report is queued and the
// Python `progress` callback is called with it on the calling thread, with the
// GIL held, one call at a time, in order, with fractions that never decrease
// within one label. Then:
//   1. an exception raised by the callback, or a signal (Ctrl-C: KeyboardInterrupt)
//      noticed while waiting, cancels the work: the next report throws
//      Cancelled inside the library, which unwinds, and the Python exception
//      is raised once the worker has stopped;
//   2. an exception thrown by the work (vs::Error, std::bad_alloc, ...) is
//      rethrown on the calling thread, where pybind11 translates it;
//   3. otherwise the work's result is returned.
// The worker is always joined before runLong returns, so `work` may capture
// locals by reference. Work that never reports cannot be cancelled early; it
// runs to its end and the interruption is raised then.
#pragma once

#include <fmt/format.h>
#include <pybind11/pybind11.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>

#include "volsample/core/error.h"

namespace vs_python {

namespace py = pybind11;

/// What the library calls with its progress: (fraction in [0, 1], label).
using ReportFn = std::function<void(double, const std::string&)>;

/// Thrown by a report after the call was cancelled; never leaves runLong.
struct Cancelled {};

namespace detail {

struct Report {
  double fraction;
  std::string label;
};

// State shared by the calling thread and the worker (and the library's threads).
struct CallState {
  std::mutex mutex;
  std::condition_variable wake;
  std::deque<Report> queue;
  bool done = false;
  bool cancelled = false;
  bool wantReports = false;
  std::optional<Report> lastQueued;

  void report(double fraction, const std::string& label) {
    std::lock_guard lock(mutex);
    if (cancelled) throw Cancelled{};
    if (!wantReports) return;
    // The library's threads finish rows out of order: keep each label's
    // fractions non-decreasing.
    if (lastQueued && lastQueued->label == label && fraction <= lastQueued->fraction) return;
    lastQueued = Report{fraction, label};
    queue.push_back(*lastQueued);
    wake.notify_one();
  }
};

}  // namespace detail

template <class Work>
auto runLong(const py::object& progress, Work&& work) -> std::invoke_result_t<Work&, ReportFn> {
  using Result = std::invoke_result_t<Work&, ReportFn>;
  if (!progress.is_none() && !PyCallable_Check(progress.ptr()))
    throw vs::Error(
        fmt::format("progress must be callable as progress(fraction, label) (got {})",
                    py::str(py::type::handle_of(progress).attr("__name__")).cast<std::string>()));
  detail::CallState state;
  state.wantReports = !progress.is_none();
  const ReportFn report = [&state](double f, const std::string& label) { state.report(f, label); };

  std::optional<Result> result;
  std::exception_ptr failure;
  std::thread worker([&] {
    try {
      result.emplace(work(report));
    } catch (...) {
      failure = std::current_exception();
    }
    std::lock_guard lock(state.mutex);
    state.done = true;
    state.wake.notify_one();
  });

  // Wait, deliver the reports, watch for signals; the GIL is held only while
  // calling back into Python.
  std::optional<py::error_already_set> pythonError;
  std::optional<detail::Report> lastDelivered;
  auto cancel = [&](py::error_already_set&& e) {
    pythonError.emplace(std::move(e));
    std::lock_guard lock(state.mutex);
    state.cancelled = true;
    state.queue.clear();
  };
  for (bool finished = false; !finished;) {
    std::deque<detail::Report> batch;
    {
      py::gil_scoped_release released;
      std::unique_lock lock(state.mutex);
      state.wake.wait_for(lock, std::chrono::milliseconds(50),
                          [&] { return state.done || !state.queue.empty(); });
      batch.swap(state.queue);
      finished = state.done;
    }
    if (pythonError) continue;
    if (PyErr_CheckSignals() != 0) {
      cancel(py::error_already_set());
      continue;
    }
    for (const detail::Report& r : batch) {
      try {
        progress(r.fraction, r.label);
        lastDelivered = r;
      } catch (py::error_already_set& e) {
        cancel(std::move(e));
        break;
      }
    }
  }
  {
    py::gil_scoped_release released;
    worker.join();
  }

  if (pythonError) throw std::move(*pythonError);
  if (failure) std::rethrow_exception(failure);
  // The stage that was reported last is complete.
  if (lastDelivered && lastDelivered->fraction < 1.0) progress(1.0, lastDelivered->label);
  return std::move(*result);
}

}  // namespace vs_python
