#pragma once
/// @file
/// One flown trial as bytes: what a campaign shard stores so that the merge rebuilds exactly what
/// the unsharded run's report would have used — the FlightSummary, the outcome's counters and
/// touchdown, the evaluator's full truth track and detections, and the data the experiment kept.
/// Every number is stored as its bytes (NaN and the last bit survive), in the writing machine's
/// byte order; a record of the other byte order, another format version, a truncated or
/// over-long record is refused with params::ConfigError naming its source.

#include <cstddef>
#include <string>
#include <vector>

#include "pcvpc/evaluation/evaluator.hpp"
#include "pcvpc/experiments/campaign.hpp"
#include "pcvpc/runner/trial.hpp"

namespace pcvpc::experiments {

/// A trial record read back.
struct TrialRecord {
  std::string fingerprint;  ///< of the campaign (campaignFingerprint)
  std::size_t index = 0;    ///< trial index in the campaign
  /// The outcome without its evaluator: the merge restores that from `track` and `features` with
  /// the spec the campaign gives (FlightEvaluator::restored).
  runner::TrialOutcome outcome;
  std::vector<evaluation::TrackPoint> track;
  std::vector<evaluation::FlightEvaluator::FeaturePoint> features;
  KeptData kept;
};

/// The record of trial `index` of the campaign `fingerprint`.
std::string trialRecordBytes(const std::string& fingerprint, std::size_t index,
                             const runner::TrialOutcome& outcome, const KeptData& kept);

/// The fingerprint and index of a record (its first bytes suffice; the rest is left empty).
TrialRecord readTrialRecordHead(const std::string& bytes, const std::string& source);

/// A whole record; `source` names it in errors.
TrialRecord readTrialRecord(const std::string& bytes, const std::string& source);

}  // namespace pcvpc::experiments
