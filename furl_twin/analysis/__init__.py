"""furl_twin.analysis"""
