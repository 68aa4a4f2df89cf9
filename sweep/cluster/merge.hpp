// `vibroshear merge OUT.h5 SHARD.h5...`: the shards' job records (SHARD.h5.journal/jobs/)
// joined into one results file OUT.h5 with its journal, as the plain sweep writes them:
// OUT.h5.journal/config.json is the sweep's config (the shards' without their "shard"
// key), the records are copied in, and the file is rebuilt by Journal::rebuild_results.
// Nothing is recomputed. `vibroshear sweep CONFIG --out OUT.h5` on the merged file then
// finds every merged job finished (and runs only what is missing).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "sweep/io/provenance.hpp"

namespace vibroshear {

struct MergeReport {
    int jobs = 0;          // in the grid
    int copied = 0;        // records copied from the shards by this merge
    int already = 0;       // already in OUT.h5's journal (an earlier merge or sweep)
    int finished = 0;      // on record and not failed, after the merge
    int failed = 0;        // recorded as failed (they are in the file, as in a plain sweep)
    std::vector<std::string> missing;  // "p=.. f=.. A=.. (shard I/N)": jobs no shard has finished
    std::vector<std::string> warnings; // records not trusted and left out, duplicates
    std::string summary_line() const;
};

// Joins the shards into `out`, whose results file records `provenance`. Throws std::runtime_error when a shard has no journal, or
// when the shards' configs differ apart from their shard spec (naming the difference), or
// when `out` exists with another config (as the sweep refuses it). With jobs missing the
// file is written with what there is (like an interrupted sweep's): the report lists them.
MergeReport merge_shards(const std::filesystem::path& out, const std::vector<std::filesystem::path>& shards,
                         const Provenance& provenance);

}  // namespace vibroshear
