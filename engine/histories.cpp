// System: the frictional contacts' tangential histories (docs/model.md §2). The pair
// loop keeps one per Verlet entry (history_); a list build renumbers the entries, so
// across it a history is keyed by its two spheres' tags (their indices at the start,
// which follow the re-sorts) and put back on the new entries.
#include "engine/system.hpp"

#include <algorithm>
#include <limits>

namespace vibroshear {

// Verlet entry e's key (see ContactHistory) from its spheres' tags; swapped: its ends
// are (b, a), so its xi is minus the keyed one.
std::uint64_t System::entry_key(std::size_t e, bool& swapped) const {
    const std::size_t pairs = verlet_.pairs();
    swapped = false;
    if (e < pairs) {
        const auto a = static_cast<std::uint64_t>(tag_[verlet_.pair_i[e] / 32u]);
        const auto b = static_cast<std::uint64_t>(tag_[verlet_.pair_j[e] / 32u]);
        swapped = b < a;
        return swapped ? (b << 32 | a) : (a << 32 | b);
    }
    const auto a = static_cast<std::uint64_t>(tag_[verlet_.wall_i[e - pairs] / 32u]);
    const auto record = static_cast<std::uint64_t>(verlet_.wall_j[e - pairs] / 32u) - static_cast<std::uint64_t>(n_);
    return a << 32 | (std::uint64_t{1} << 31) | record;
}

HistoryMap System::history_by_key() const {
    HistoryMap out;
    const double live = static_cast<double>(step_) - 1.0;
    for (std::size_t e = 0; e < history_.size(); ++e) {
        if (!(history_[e][3] >= live)) continue;
        bool swapped;
        const std::uint64_t key = entry_key(e, swapped);
        Vec4 h = history_[e];
        if (swapped) h = Vec4{-h[0], -h[1], -h[2], h[3]};
        out.emplace(key, h);
    }
    return out;
}

void System::set_histories(const HistoryMap& by_key) {
    history_.assign(verlet_.size(), Vec4{0.0, 0.0, 0.0, -std::numeric_limits<double>::infinity()});
    if (by_key.empty()) return;
    for (std::size_t e = 0; e < history_.size(); ++e) {
        bool swapped;
        const Vec4* found = by_key.find(entry_key(e, swapped));
        if (!found) continue;
        const Vec4 h = *found;
        history_[e] = swapped ? Vec4{-h[0], -h[1], -h[2], h[3]} : h;
    }
}

// The live histories: those updated at this step (a system between runs: its last
// force evaluation was at this step).
std::vector<System::ContactHistory> System::histories() const {
    std::vector<ContactHistory> out;
    if (!friction_) return out;
    for (const auto& [key, h] : history_by_key())
        if (h[3] == static_cast<double>(step_)) out.push_back({key, h[0], h[1], h[2]});
    std::sort(out.begin(), out.end(), [](const ContactHistory& a, const ContactHistory& b) { return a.key < b.key; });
    return out;
}

}  // namespace vibroshear
