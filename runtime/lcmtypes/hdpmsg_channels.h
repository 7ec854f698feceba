/* The recognizer's LCM channels: what its clients (the teacher, the scene
 * process, the tests) publish requests on and hear results on. Beside the
 * message types, so that a client needs only libhdpmsg's headers, never the
 * recognizer's. Copied into build/lcmtypes/c with the generated headers. */
#ifndef HDPMSG_CHANNELS_H
#define HDPMSG_CHANNELS_H

#define HDPMSG_CH_REQUEST_BOW "HDP_REQUEST_BOW"       /* hdpmsg_request_bow_t, clients -> recognizer */
#define HDPMSG_CH_REQUEST_CLOUD "HDP_REQUEST_CLOUD"   /* hdpmsg_request_cloud_t, clients -> recognizer */
#define HDPMSG_CH_RESULT "HDP_RESULT"                 /* hdpmsg_result_t, one per request */
#define HDPMSG_CH_STATUS_REQUEST "HDP_STATUS_REQUEST" /* hdpmsg_status_request_t */
#define HDPMSG_CH_STATUS "HDP_STATUS"                 /* hdpmsg_model_status_t, one per status request */
/* The fleet (issue 31, docs/fleet.md). */
#define HDPMSG_CH_FLEET "HDP_FLEET"                   /* hdpmsg_fleet_category_t, recognizer <-> recognizers and bridges */
#define HDPMSG_CH_FLEET_SYNC "HDP_FLEET_SYNC"         /* hdpmsg_fleet_category_t, no blob: "send me what you know" */
#define HDPMSG_CH_FLEET_REQUEST "HDP_FLEET_REQUEST"   /* hdpmsg_fleet_request_t, person -> recognizer */
#define HDPMSG_CH_FLEET_LIST "HDP_FLEET_LIST"         /* hdpmsg_fleet_list_t, one per list request */

#endif
