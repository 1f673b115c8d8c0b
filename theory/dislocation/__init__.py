"""The dislocation pair of the vacancy: the glide frame, the Peach-Koehler force and the passing
estimate (resolved shear, passing stress and strain)."""
