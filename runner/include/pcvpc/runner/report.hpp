#pragma once
/// @file
/// Forwarding header: the report helpers live in experiments/ (pcvpc/experiments/report.hpp). The
/// log replay tool still names them runner::num; it moves to the new header with the replay
/// library, and this file goes then.

#include "pcvpc/experiments/report.hpp"

namespace pcvpc::runner {

using experiments::Fields;
using experiments::jsonString;
using experiments::meanFinite;
using experiments::num;
using experiments::Row;
using experiments::writeMarkdownTable;

}  // namespace pcvpc::runner
