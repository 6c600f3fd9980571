"""furl_twin.sim"""
