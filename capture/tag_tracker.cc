#include "capture/tag_tracker.h"
