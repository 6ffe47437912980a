/* The LCM channel names of vsncal's messages: one home for every program
 * (the edge, vsncal, vsnsim, the benchmarks, the tests). C and C++.
 *
 *   VSN_BLOBS_<id>     vsn.blob_list_t    edge -> host, one per frame
 *   VSN_STATUS_<id>    vsn.edge_status_t  edge -> host, about once a second
 *   VSN_CONFIG_<id>    vsn.edge_config_t  host -> one edge
 *   VSN_CONFIG_all     vsn.edge_config_t  host -> every edge
 *   VSN_MARKERS3D      vsn.markers3d_t    vsncal track, one per frame
 *   VSN_BODIES         vsn.rigid_body_t   vsncal track --bodies
 *   VSN_CALIB_STATUS   vsn.calib_status_t vsncal track, about once a second
 *
 * <id> is the camera id in decimal without leading zeros. */
#ifndef VSN_PROTO_VSN_CHANNELS_H
#define VSN_PROTO_VSN_CHANNELS_H

#define VSN_CHANNEL_BLOBS_PREFIX "VSN_BLOBS_"
#define VSN_CHANNEL_STATUS_PREFIX "VSN_STATUS_"
#define VSN_CHANNEL_CONFIG_PREFIX "VSN_CONFIG_"
#define VSN_CHANNEL_CONFIG_ALL "VSN_CONFIG_all"
#define VSN_CHANNEL_MARKERS3D "VSN_MARKERS3D"
#define VSN_CHANNEL_BODIES "VSN_BODIES"
#define VSN_CHANNEL_CALIB_STATUS "VSN_CALIB_STATUS"

#endif /* VSN_PROTO_VSN_CHANNELS_H */
