/**
 * @file granflow.h
 * @brief Umbrella header of the granflow library: the headers of the stages
 * this build holds (granflow/config.h).
 */
#ifndef GRANFLOW_H
#define GRANFLOW_H
#include "granflow/config.h"
#include "core.h"
#include "scene.h"
#if GF_HAVE_PARTICLES
#include "dem.h"
#endif
#if GF_HAVE_FIELDS
#include "fields.h"
#endif
#if GF_HAVE_FIT
#include "fit.h"
#include "compaction.h"
#endif
#if GF_HAVE_HYDRO
#include "hydro.h"
#endif
#if GF_HAVE_MIX
#include "mix.h"
#endif
#if GF_HAVE_ONLINE
#include "envelope.h"
#endif
#endif
