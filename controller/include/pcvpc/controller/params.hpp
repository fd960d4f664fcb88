#pragma once
/// @file
/// Former name of controller_params.hpp, kept while the experiment containers still include it.
#include "pcvpc/controller/controller_params.hpp"
