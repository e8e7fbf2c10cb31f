#include "capture/tag_observation.h"
