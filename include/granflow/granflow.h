/**
 * @file granflow.h
 * @brief Umbrella header of the granflow library.
 */
#ifndef GRANFLOW_H
#define GRANFLOW_H
#include "core.h"
#include "scene.h"
#include "dem.h"
#include "fields.h"
#include "fit.h"
#include "compaction.h"
#include "hydro.h"
#include "mix.h"
#endif
