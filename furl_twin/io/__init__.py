"""furl_twin.io"""
