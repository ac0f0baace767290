"""What the boat sees and decides, for people to watch: ``scene`` turns the guidance's picture
into plain messages (JSON and GeoJSON, pure), ``foxglove_sink`` sends them to Foxglove, live
over a WebSocket and into an MCAP file (foxglove-sdk)."""
