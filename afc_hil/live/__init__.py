"""Live view: a run's channels served over the Foxglove WebSocket protocol while it runs.

- :class:`~afc_hil.live.server.LiveServer`: a foxglove-sdk WebSocket server on 127.0.0.1, one
  channel per session channel, created at its first message with the MCAP file's JSON schema
  (:func:`afc_hil.sessions.encoding.json_schema`) and the same message bytes
  (:class:`~afc_hil.sessions.encoding.ChannelCodec`), stamped ``round(t·1e9)`` ns as in the file;
- :class:`~afc_hil.live.observer.LiveObserver`: the co-simulation's observer that publishes every
  tick; :class:`~afc_hil.live.pace.PaceObserver` paces the co-simulation to a multiple of real time;
- :mod:`afc_hil.live.relay`: the hil nodes' hand-off (a non-blocking UDP datagram per tick from
  the node's writer thread to the hil parent; what cannot be sent is dropped and counted);
- :class:`~afc_hil.live.hil_view.HilLiveView`: the parent's side: joins the rig's and the
  controller's part of each tick with the co-simulation's ``row_merger`` and publishes the
  merged session's channels.
"""
