// The progress display of a sweep on stderr (see progress.hpp).
#include "sweep/run/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace vibroshear {

double first_summary_delay(double interval) { return std::min(interval, 60.0); }

std::string format_duration(double seconds) {
    if (!std::isfinite(seconds) || seconds < 0) return "?";
    const auto s = static_cast<long long>(std::llround(seconds));
    char buf[32];
    if (s >= 3600) std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", s / 3600, (s / 60) % 60, s % 60);
    else std::snprintf(buf, sizeof buf, "%lld:%02lld", s / 60, s % 60);
    return buf;
}

Progress::Progress(int total_jobs, int already_done, double pending_cost, int slots, ProgressMode mode,
                   double interval)
    : total_(total_jobs), done_before_(already_done), slots_(slots), pending_cost_(pending_cost),
      live_(mode != ProgressMode::never && ::isatty(STDERR_FILENO)),
      lines_(mode != ProgressMode::never && !::isatty(STDERR_FILENO)), interval_(interval),
      start_(std::chrono::steady_clock::now()), slot_cost_(slots, 0.0), slot_fraction_(slots, 0.0) {
    if (live_ || lines_) thread_ = std::thread([this] { loop(); });
}

Progress::~Progress() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    if (live_) std::fprintf(stderr, "\r%s\n", line().c_str());
    if (lines_) std::fprintf(stderr, "%s\n", stamped(line()).c_str());
}

void Progress::started(int slot, double cost) {
    std::lock_guard lock(mutex_);
    slot_cost_[slot] = cost;
    slot_fraction_[slot] = 0.0;
}

void Progress::advanced(int slot, double fraction) {
    std::lock_guard lock(mutex_);
    slot_fraction_[slot] = fraction;
}

std::string Progress::stamped(const std::string& text) const {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    return "vibroshear [" + format_duration(elapsed) + "] " + text;
}

void Progress::finished(int slot, bool failed, const std::string& what) {
    if (lines_ && !what.empty()) {
        const std::string text = stamped(what) + "\n";
        std::fputs(text.c_str(), stderr);
        std::fflush(stderr);
    }
    std::lock_guard lock(mutex_);
    cost_done_ += slot_cost_[slot] * std::max(1.0, slot_fraction_[slot]);
    cost_grown_ += slot_cost_[slot] * std::max(0.0, slot_fraction_[slot] - 1.0);
    slot_cost_[slot] = 0.0;
    slot_fraction_[slot] = 0.0;
    ++done_;
    if (failed) ++failed_;
}

void Progress::stopped(int slot) {
    std::lock_guard lock(mutex_);
    slot_cost_[slot] = 0.0;
    slot_fraction_[slot] = 0.0;
}

std::string Progress::line() const {
    std::lock_guard lock(mutex_);
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    int running = 0;
    double partial = 0.0;
    for (int s = 0; s < slots_; ++s)
        if (slot_cost_[s] > 0) {
            ++running;
            partial += slot_cost_[s] * slot_fraction_[s];
        }
    const double done_cost = cost_done_ + partial;
    const double pending_cost = estimate_locked();
    const int done = done_before_ + done_;
    std::ostringstream os;
    os << "jobs " << done << "/" << total_ << " done, " << running << " running, " << (total_ - done - running)
       << " left";
    if (failed_ > 0) os << " (" << failed_ << " failed)";
    os << " | elapsed " << format_duration(elapsed) << " | ETA ";
    if (done_cost > 0 && pending_cost > done_cost) os << format_duration(elapsed * (pending_cost - done_cost) / done_cost);
    else if (done_cost >= pending_cost) os << "0:00";
    else os << "?";
    return os.str();
}

double Progress::estimate_locked() const {
    double grown = cost_grown_;
    for (int s = 0; s < slots_; ++s) grown += slot_cost_[s] * std::max(0.0, slot_fraction_[s] - 1.0);
    return pending_cost_ + grown;
}

double Progress::estimated_cost() const {
    std::lock_guard lock(mutex_);
    return estimate_locked();
}

void Progress::loop() {
    if (live_) {
        while (!stop_) {
            std::fprintf(stderr, "\r%s   ", line().c_str());
            std::fflush(stderr);
            for (int i = 0; i < 10 && !stop_; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
        return;
    }
    // Line mode: the first summary within a minute (a sweep's first jobs may take much
    // longer), then every interval_ seconds (the end's comes from the destructor).
    auto next = std::chrono::steady_clock::now() + std::chrono::duration<double>(first_summary_delay(interval_));
    while (!stop_) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        if (std::chrono::steady_clock::now() < next || stop_) continue;
        const std::string text = stamped(line()) + "\n";
        std::fputs(text.c_str(), stderr);
        std::fflush(stderr);
        next += std::chrono::duration<double>(interval_);
    }
}

}  // namespace vibroshear
