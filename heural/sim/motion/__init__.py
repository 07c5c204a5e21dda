"""How robots move: the adapters over planning's A* (`traffic`) and PIBT (`stepwise`), and the queues they share."""
