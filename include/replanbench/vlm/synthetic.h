// Synthetic models: seeded, deterministic stand-ins for the paper's three configurations, each
// playing a profile (synthetic_profile.h). A model answers in a real model's wire format (a
// chat-completions body read by the same decoder and parser as the HTTP path); its latency is
// modelled (Response::latency_modelled), never slept. What it decides from and how each role
// errs: docs/ARCHITECTURE.md, vlm. Results of synthetic models are labelled so everywhere.
//
// Threads: pure functions of (profile, request, seed). Errors: none thrown; an answer's failures
// are outcomes of the decoder.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "replanbench/vlm/synthetic_profile.h"
#include "replanbench/vlm/types.h"

namespace replanbench::vlm {

// The internal checker's truth for a fixation proposal, judged the way a real checker would
// from the candidate poses: with k = min(3, number of valid candidates), the proposal is
// consistent when k >= 1 and its first k ids are distinct valid candidates (the ids move the
// instructed way by at least the minimum fraction, valid first); ids after the k-th are not
// judged, so a step with fewer than three valid candidates can be passed. Otherwise the error is
// kOpposite (the first failing id moves the wrong way), kTooSmall (it moves the right way but
// too little, or is not a known candidate) when that id is the first, else kFallback.
ProposalError ConsistentProposal(const std::vector<CandidateTruth>& candidates,
                                 const std::vector<std::string>& ids);

// The wire-format body a synthetic model returns for `request`, drawn with `seed`: a
// chat-completions response JSON text, plus the modelled latency. Exposed for tests and for the
// convergence checks; the synthetic Client wraps it.
struct SyntheticReply {
  std::string body;        // chat.completion JSON
  double latency_s = 0.0;  // modelled
};
SyntheticReply SyntheticAnswer(const SyntheticProfile& profile, const Request& request,
                               std::uint64_t seed);

}  // namespace replanbench::vlm
