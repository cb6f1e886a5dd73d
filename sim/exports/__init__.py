"""Exports of plans and flights to the files other tools read: autopilots' missions, maps and Tacview.

One module per format (:mod:`.qgc`, :mod:`.wpl`, :mod:`.geojson`, :mod:`.kml`, :mod:`.acmi`), the
decimation every waypoint format shares (:mod:`.decimation`), the waypoints of a scenario's vehicles
in latitude and longitude (:mod:`.routes`), the rings of equal exposure rate (:mod:`.rings`) and
:func:`rosefly.sim.exports.export.export` behind ``rosefly export``.
"""
